// Tests for text/tokenizer: case, whitespace, punctuation, hyphens, clitics, numbers.
#include "umf/generator/text/tokenizer.h"

#include <gtest/gtest.h>

namespace umf::text {
namespace {

using Tokens = std::vector<std::string>;

TEST(TokenizerTest, EmptyAndBlankTextGiveNoTokens) {
  EXPECT_TRUE(tokenize("").empty());
  EXPECT_TRUE(tokenize("   \t\n\r\v\f  ").empty());
}

TEST(TokenizerTest, LowerCasesAsciiAndSplitsOnWhitespace) {
  EXPECT_EQ(tokenize("A Person  WALKS\tforward\n"), (Tokens{"a", "person", "walks", "forward"}));
  // non-ASCII bytes are left as they are (no Unicode case mapping)
  EXPECT_EQ(tokenize("Café ÉTÉ"), (Tokens{"café", "ÉtÉ"}));
}

TEST(TokenizerTest, PunctuationIsOneTokenPerCharacter) {
  EXPECT_EQ(tokenize("walks, then stops."), (Tokens{"walks", ",", "then", "stops", "."}));
  EXPECT_EQ(tokenize("(slowly)!?"), (Tokens{"(", "slowly", ")", "!", "?"}));
  EXPECT_EQ(tokenize("\"jump\"; [up] {down}: x/y"), (Tokens{"\"", "jump", "\"", ";", "[", "up", "]",
                                                            "{", "down", "}", ":", "x", "/", "y"}));
  EXPECT_EQ(tokenize("..."), (Tokens{".", ".", "."}));
}

TEST(TokenizerTest, HyphenBetweenLettersJoinsOtherwiseSplits) {
  EXPECT_EQ(tokenize("left-handed T-pose"), (Tokens{"left-handed", "t-pose"}));
  EXPECT_EQ(tokenize("counter-clockwise"), (Tokens{"counter-clockwise"}));
  EXPECT_EQ(tokenize("walks - then"), (Tokens{"walks", "-", "then"}));
  EXPECT_EQ(tokenize("well-"), (Tokens{"well", "-"}));
  EXPECT_EQ(tokenize("-left"), (Tokens{"-", "left"}));
  EXPECT_EQ(tokenize("a--b"), (Tokens{"a", "-", "-", "b"}));
  // next to a digit a hyphen splits, so the number is spelled
  EXPECT_EQ(tokenize("3-step"), (Tokens{"three", "-", "step"}));
}

TEST(TokenizerTest, CliticsSplitGloveStyle) {
  EXPECT_EQ(tokenize("the person's arm"), (Tokens{"the", "person", "'s", "arm"}));
  EXPECT_EQ(tokenize("don't can't won't"), (Tokens{"do", "n't", "ca", "n't", "wo", "n't"}));
  EXPECT_EQ(tokenize("they're we'll I've I'm he'd"),
            (Tokens{"they", "'re", "we", "'ll", "i", "'ve", "i", "'m", "he", "'d"}));
  EXPECT_EQ(tokenize("PERSON'S"), (Tokens{"person", "'s"}));
  // other apostrophes are punctuation
  EXPECT_EQ(tokenize("'hello' players' o'clock"),
            (Tokens{"'", "hello", "'", "players", "'", "o", "'", "clock"}));
  EXPECT_EQ(tokenize("it'sa"), (Tokens{"it", "'", "sa"}));
}

TEST(TokenizerTest, TypographicQuotesAndDashesBecomeAscii) {
  EXPECT_EQ(tokenize("person\xE2\x80\x99s \xE2\x80\x9Cjump\xE2\x80\x9D"),
            (Tokens{"person", "'s", "\"", "jump", "\""}));
  EXPECT_EQ(tokenize("walks \xE2\x80\x94 runs"), (Tokens{"walks", "-", "runs"}));
}

TEST(TokenizerTest, SmallIntegersBecomeWords) {
  EXPECT_EQ(tokenize("3 people"), (Tokens{"three", "people"}));
  EXPECT_EQ(tokenize("3 people"), tokenize("three people"));
  EXPECT_EQ(tokenize("0 10 19"), (Tokens{"zero", "ten", "nineteen"}));
  EXPECT_EQ(tokenize("20 21 99"), (Tokens{"twenty", "twenty-one", "ninety-nine"}));
  EXPECT_EQ(tokenize("21 steps"), tokenize("twenty-one steps"));
  EXPECT_EQ(tokenize("turns 180 degrees"),
            (Tokens{"turns", "one", "hundred", "eighty", "degrees"}));
  EXPECT_EQ(tokenize("100 360 999"), (Tokens{"one", "hundred", "three", "hundred", "sixty", "nine",
                                             "hundred", "ninety-nine"}));
  EXPECT_EQ(tokenize("(2)."), (Tokens{"(", "two", ")", "."}));
}

TEST(TokenizerTest, OtherNumbersStayDigits) {
  EXPECT_EQ(tokenize("1000 2024 007 05"), (Tokens{"1000", "2024", "007", "05"}));
  EXPECT_EQ(tokenize("1.5 m, 1,000 steps"), (Tokens{"1.5", "m", ",", "1,000", "steps"}));
  EXPECT_EQ(tokenize("3d f16 2nd"), (Tokens{"3d", "f16", "2nd"}));
  EXPECT_EQ(tokenize("ends at 5."), (Tokens{"ends", "at", "five", "."}));
}

TEST(TokenizerTest, NumberWords) {
  EXPECT_EQ(number_words(0), (Tokens{"zero"}));
  EXPECT_EQ(number_words(7), (Tokens{"seven"}));
  EXPECT_EQ(number_words(40), (Tokens{"forty"}));
  EXPECT_EQ(number_words(45), (Tokens{"forty-five"}));
  EXPECT_EQ(number_words(200), (Tokens{"two", "hundred"}));
  EXPECT_EQ(number_words(305), (Tokens{"three", "hundred", "five"}));
  EXPECT_EQ(number_words(kMaxSpelledNumber), (Tokens{"nine", "hundred", "ninety-nine"}));
}

TEST(TokenizerTest, ControlBytesSeparateTokens) {
  EXPECT_EQ(tokenize(std::string("walk\0run", 8)), (Tokens{"walk", "run"}));
  EXPECT_EQ(tokenize("walk\x7Frun"), (Tokens{"walk", "run"}));
}

}  // namespace
}  // namespace umf::text
