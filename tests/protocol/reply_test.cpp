// Reply formatter tests: every reply example of the protocol page, exactly.
#include <gtest/gtest.h>

#include <string>

#include "protocol/reply.hpp"

namespace lss::protocol {
namespace {

TEST(Reply, PageExamples) {
  EXPECT_EQ(format_reply(5, "QD", 1443).view(), "*5QD1443\r");
  EXPECT_EQ(format_reply(5, "QSR", 4).view(), "*5QSR4\r");
  EXPECT_EQ(format_reply(5, "QSR", 20).view(), "*5QSR20\r");
  EXPECT_EQ(format_reply(5, "QS", 300).view(), "*5QS300\r");
  EXPECT_EQ(format_reply(5, "QO", -13).view(), "*5QO-13\r");
  EXPECT_EQ(format_reply(5, "QAR", 1800).view(), "*5QAR1800\r");  // page's *5AR1800 is a typo
  EXPECT_EQ(format_reply(5, "QP", 2334).view(), "*5QP2334\r");
  EXPECT_EQ(format_reply(5, "QP", -2500).view(), "*5QP-2500\r");
  EXPECT_EQ(format_reply(5, "QD", 132).view(), "*5QD132\r");
  EXPECT_EQ(format_reply(5, "QDT", 6783).view(), "*5QDT6783\r");
  EXPECT_EQ(format_reply(5, "QDT").view(), "*5QDT\r");
  EXPECT_EQ(format_reply(5, "QWD", 900).view(), "*5QWD900\r");
  EXPECT_EQ(format_reply(5, "QWR", 40).view(), "*5QWR40\r");
  EXPECT_EQ(format_reply(5, "QSD", 1800).view(), "*5QSD1800\r");
  EXPECT_EQ(format_reply(5, "QLED", 5).view(), "*5QLED5\r");
  EXPECT_EQ(format_reply(5, "QG", -1).view(), "*5QG-1\r");
  EXPECT_EQ(format_reply(5, "QID", 5).view(), "*5QID5\r");  // ruling: the page's *QID5 lacks the id
  EXPECT_EQ(format_reply(5, "QB", 115200).view(), "*5QB115200\r");
  EXPECT_EQ(format_reply(5, "QFD", 64).view(), "*5QFD64\r");
  EXPECT_EQ(format_reply(5, "QFD", std::string_view("DIS")).view(), "*5QFDDIS\r");
  EXPECT_EQ(format_reply(5, "QMS", std::string_view("LSS-HS1")).view(), "*5QMSLSS-HS1\r");
  EXPECT_EQ(format_reply(5, "QMS", std::string_view("LSS-ST1")).view(), "*5QMSLSS-ST1\r");
  EXPECT_EQ(format_reply(5, "QN", 12345678).view(), "*5QN12345678\r");
  EXPECT_EQ(format_reply(5, "QF", 411).view(), "*5QF411\r");
  for (int s = 0; s <= 10; ++s) EXPECT_EQ(format_reply(5, "Q", s).view(), "*5Q" + std::to_string(s) + "\r");
  EXPECT_EQ(format_reply(5, "QV", 11200).view(), "*5QV11200\r");
  EXPECT_EQ(format_reply(5, "QT", 564).view(), "*5QT564\r");
  EXPECT_EQ(format_reply(5, "QC", 140).view(), "*5QC140\r");
  EXPECT_EQ(format_reply(5, "QAH", 3).view(), "*5QAH3\r");
}

TEST(Reply, NoLeadingZerosAndBareCr) {
  EXPECT_EQ(format_reply(0, "QD", 0).view(), "*0QD0\r");
  EXPECT_EQ(format_reply(254, "QD", 7).view(), "*254QD7\r");
  EXPECT_EQ(format_reply(255, "QID", 3).view(), "*255QID3\r");
  EXPECT_EQ(format_reply(10, "QD", -2147483647 - 1).view(), "*10QD-2147483648\r");
  EXPECT_EQ(format_reply(10, "QD", 2147483647).view(), "*10QD2147483647\r");
  EXPECT_EQ(format_reply(1, "QD", 5).view().find('\n'), std::string_view::npos);
}

TEST(Reply, TextIsBoundedAndPrintable) {
  const std::string long_text(200, 'A');
  const Reply r = format_reply(5, "QMS", std::string_view(long_text));
  EXPECT_EQ(r.view().size(), r.data.size());
  EXPECT_EQ(r.view().back(), '\r');
  EXPECT_EQ(format_reply(5, "QMS", std::string_view("A\rB\nC")).view(), "*5QMSABC\r");
}

}  // namespace
}  // namespace lss::protocol
