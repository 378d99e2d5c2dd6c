// Standard simulated camera rigs (intrinsics and body-to-camera extrinsics T_b_c) mounted on
// the simulator's body frame (x forward, y left, z up); camera frames are z forward, y down.
#pragma once

#include "camera/rig.h"
#include "geometry/se3.h"

namespace geoflow {

// One EuRoC cam0-like camera: 752x480 pinhole-radtan looking forward (camera z = body x).
Rig make_mono_pinhole_rig();
// Two of those, cam1 11 cm to the right of cam0 (along camera x).
Rig make_stereo_pinhole_rig();
// Front, left (+90 deg yaw) and right (-90 deg yaw) Kannala-Brandt fisheyes, 640x480, an image
// circle of about 190 deg that fits the image width.
Rig make_rig3_fisheye();
// Front, left (+90 deg yaw) and right (-90 deg yaw) 752x480 pinholes of 110 deg horizontal
// field of view (fx = 263 px, 84 deg vertical): neighbours overlap by 20 deg at the image edges
// (about 110 px), no parallel stereo pair.
Rig make_rig3_pinhole();
// Hilti/Alphasense-like 720x540 pinhole-radtan: cam0/cam1 front stereo (11 cm), cam2 left,
// cam3 right, cam4 looking up.
Rig make_rig5_pinhole();
// KITTI-like forward stereo for driving: two 1241x376 pinholes (fx = fy = 718.856, KITTI
// odometry sequence 00's rectified calibration), no distortion, 0.54 m baseline (cam1 to the
// right), mounted at the body origin.
Rig make_kitti_stereo_rig();

// Rotation R_b_c of a camera whose optical axis (camera z) points along body yaw `yaw_rad`
// from body x and pitched up by `pitch_up_rad`, with camera x pointing to the body's right
// of that direction and camera y downwards.
Eigen::Matrix3d camera_mount_rotation(double yaw_rad, double pitch_up_rad = 0.0);

}  // namespace geoflow
