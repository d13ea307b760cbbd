#include "io/layout.h"

#include <gtest/gtest.h>

#include "io/input_error.h"

namespace haulsim::io {
namespace {

TEST(Layout, ParsesLongAndShortForms) {
  auto t = ParseLayout("2*HXD1 + 54*C80 + 2*HXD1 + 54*C80");
  ASSERT_EQ(t.size(), 4u);
  EXPECT_EQ(t[0].count, 2);
  EXPECT_EQ(t[0].name, "HXD1");
  EXPECT_EQ(t[1].count, 54);
  EXPECT_EQ(t[1].name, "C80");
  t = ParseLayout("2L+54W+2L+54W");
  ASSERT_EQ(t.size(), 4u);
  EXPECT_EQ(t[2].name, "L");
  EXPECT_EQ(t[3].count, 54);
  t = ParseLayout(" C70 ");
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t[0].count, 1);
  EXPECT_EQ(FormatLayout(ParseLayout("1L+36W+1L")), "1*L + 36*W + 1*L");
}

TEST(Layout, SyntaxErrorsNameTheColumn) {
  for (const char* bad : {"", "2*C70+", "2**C70", "2L 54W", "0*C70", "+2L", "2L++54W", "3*"}) {
    try {
      ParseLayout(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("column"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace haulsim::io
