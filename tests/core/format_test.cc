// The one printf-style formatter (core/format.h).
#include "epinet/core/format.h"

#include <gtest/gtest.h>

#include <string>

namespace epinet {
namespace {

TEST(Format, FormatsLikePrintf) { EXPECT_EQ(Format("%s=%.3g (%d)", "rho", 0.98765, 7), "rho=0.988 (7)"); }

TEST(Format, HoldsTextLongerThanAnyStackBuffer) {
  const std::string long_text(5000, 'x');
  const std::string out = Format("[%s]", long_text.c_str());
  EXPECT_EQ(out.size(), 5002u);
  EXPECT_EQ(out.front(), '[');
  EXPECT_EQ(out.back(), ']');
}

TEST(Format, EmptyFormatIsEmpty) { EXPECT_EQ(Format("%s", ""), ""); }

}  // namespace
}  // namespace epinet
