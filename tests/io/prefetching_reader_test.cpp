#include "io/prefetching_reader.h"

#include <gtest/gtest.h>

#include "io/euroc_reader.h"
#include "io_test_util.h"

namespace geoflow {
namespace {

using test::FakeEurocSpec;
using test::TempDir;

// Every frame of `reader` until the end or an error; *error gets its message.
std::vector<MultiFrame> read_all(DatasetReader* reader, std::string* error) {
  std::vector<MultiFrame> frames;
  MultiFrame frame;
  try {
    while (reader->next(&frame)) frames.push_back(frame);
  } catch (const Error& e) {
    *error = e.what();
  }
  return frames;
}

void expect_same_frames(const std::vector<MultiFrame>& a, const std::vector<MultiFrame>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].index, b[i].index);
    EXPECT_EQ(a[i].t_ns, b[i].t_ns);
    ASSERT_EQ(a[i].images.size(), b[i].images.size());
    for (std::size_t k = 0; k < a[i].images.size(); ++k) {
      EXPECT_EQ(cv::norm(a[i].images[k], b[i].images[k], cv::NORM_INF), 0.0) << "frame " << i << " camera " << k;
    }
    ASSERT_EQ(a[i].imu.size(), b[i].imu.size());
    for (std::size_t j = 0; j < a[i].imu.size(); ++j) EXPECT_EQ(a[i].imu[j].t_ns, b[i].imu[j].t_ns);
  }
}

TEST(PrefetchingReader, SameFramesInTheSameOrderAndRewinds) {
  TempDir dir;
  FakeEurocSpec spec;
  spec.num_cameras = 2;
  spec.num_frames = 12;
  test::make_fake_euroc(dir.path(), spec);
  EurocReader plain(dir.path().string());
  std::string error;
  const std::vector<MultiFrame> expected = read_all(&plain, &error);
  ASSERT_EQ(expected.size(), 12u);
  ASSERT_TRUE(error.empty());

  for (std::size_t capacity : {1u, 3u, 64u}) {
    PrefetchingReader reader(std::make_unique<EurocReader>(dir.path().string()), capacity);
    EXPECT_EQ(reader.num_frames(), 12u);
    EXPECT_EQ(reader.num_cameras(), 2u);
    expect_same_frames(read_all(&reader, &error), expected);
    EXPECT_TRUE(error.empty());
    MultiFrame frame;
    EXPECT_FALSE(reader.next(&frame));  // stays at the end
    reader.rewind();
    expect_same_frames(read_all(&reader, &error), expected);
    // Rewound in the middle, while the thread reads ahead.
    reader.rewind();
    ASSERT_TRUE(reader.next(&frame));
    ASSERT_TRUE(reader.next(&frame));
    reader.rewind();
    expect_same_frames(read_all(&reader, &error), expected);
  }
}

TEST(PrefetchingReader, AnErrorComesAfterTheFramesBeforeIt) {
  TempDir dir;
  FakeEurocSpec spec;
  spec.num_cameras = 1;
  spec.num_frames = 10;
  const test::FakeEuroc fake = test::make_fake_euroc(dir.path(), spec);
  // Frame 6's image is not a PNG any more.
  test::write_file(dir.path() / "mav0" / "cam0" / "data" / (std::to_string(fake.camera_t[0][6]) + ".png"), "broken");
  std::string plain_error, error;
  EurocReader plain(dir.path().string());
  const std::vector<MultiFrame> expected = read_all(&plain, &plain_error);
  ASSERT_EQ(expected.size(), 6u);
  ASSERT_FALSE(plain_error.empty());

  PrefetchingReader reader(std::make_unique<EurocReader>(dir.path().string()), 4);
  expect_same_frames(read_all(&reader, &error), expected);
  EXPECT_EQ(error, plain_error);  // the same message, naming the file
  EXPECT_NE(error.find(std::to_string(fake.camera_t[0][6])), std::string::npos) << error;
}

TEST(PrefetchingReader, RejectsNoReaderAndZeroCapacity) {
  TempDir dir;
  test::make_fake_euroc(dir.path(), FakeEurocSpec());
  EXPECT_THROW(PrefetchingReader(nullptr, 2), Error);
  EXPECT_THROW(PrefetchingReader(std::make_unique<EurocReader>(dir.path().string()), 0), Error);
}

}  // namespace
}  // namespace geoflow
