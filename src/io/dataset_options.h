// Options shared by every dataset reader (synchronization tolerances, depth scale, time range).
// Kept free of OpenCV so that the system configuration can embed them cheaply.
#pragma once

#include <cstdint>
#include <string>

namespace geoflow {

struct DatasetReaderOptions {
  // Camera frames whose timestamps differ by at most this form one multi-frame; frames without
  // partners are dropped and listed in the sync report.
  int64_t sync_tolerance_ns = 2'000'000;
  // A depth image belongs to the colour/gray frame nearest in time within this (TUM's
  // associate.py uses 0.02 s: the Kinect's RGB and depth streams are not triggered together).
  int64_t depth_tolerance_ns = 20'000'000;
  // 16-bit depth PNG units per metre (TUM and our simulator: 5000).
  double depth_scale = 5000.0;
  // Time range relative to the first synchronized frame; end < 0 means "to the end".
  int64_t start_offset_ns = 0;
  int64_t end_offset_ns = -1;
  // Convert colour images to 8-bit gray (both front-ends work on gray images).
  bool grayscale = true;
  // Bits in use of 16-bit intensity images (12-bit sensors store 0..4095): they are scaled by
  // 2^(8 - bits) to 8 bits. 0 = detected per camera from its first image (the bits its maximum
  // needs, at least 10); 16-bit depth images are never scaled so.
  int image_bits = 0;
  // TUM RGB-D without camchain.yaml: "fr1", "fr2", "fr3" or "ros" (525/525/319.5/239.5);
  // empty = guess from the folder name (rgbd_dataset_freiburg1_* -> fr1).
  std::string tum_intrinsics;
};

}  // namespace geoflow
