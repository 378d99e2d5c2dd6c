#include "common/error.h"

#include <gtest/gtest.h>

namespace geoflow {
namespace {

TEST(InputError, NamesFileAndLine) {
  const InputError e("/data/imu0/data.csv", "expected 7 columns, got 3", 12);
  EXPECT_STREQ(e.what(), "/data/imu0/data.csv:12: expected 7 columns, got 3");
  EXPECT_EQ(e.file(), "/data/imu0/data.csv");
  EXPECT_EQ(e.line(), 12);
  EXPECT_EQ(e.message(), "expected 7 columns, got 3");
}

TEST(InputError, OmitsLineWhenUnknown) {
  const InputError e("calib.yaml", "missing key 'intrinsics'");
  EXPECT_STREQ(e.what(), "calib.yaml: missing key 'intrinsics'");
}

TEST(InputError, IsAnError) {
  try {
    throw InputError("x", "y");
  } catch (const Error& e) {
    SUCCEED();
    return;
  }
  FAIL();
}

}  // namespace
}  // namespace geoflow
