# Plain C++ libraries (no GStreamer), then lib/gst, the only one that uses GStreamer.
lib_inc = include_directories('.')

ti_core_lib = static_library('ti_core',
  'core/point_cloud.cpp',
  'core/rgbd_frame.cpp',
  'core/camera.cpp',
  'core/rig.cpp',
  'core/skeleton.cpp',
  'core/number_list.cpp',
  'core/mesh_samples.cpp',
  'core/chess_board.cpp',
  include_directories: lib_inc,
  dependencies: [eigen_dep, opencv_dep],
  pic: true)
ti_core_dep = declare_dependency(link_with: ti_core_lib, include_directories: lib_inc,
  dependencies: [eigen_dep, opencv_dep])

# The file formats (as PCL's and Open3D's io modules): PLY point clouds, BVH motion files, the YAML
# rig file, the JSON skeleton and pose files, and the typed-field reader they share.
ti_io_lib = static_library('ti_io',
  'io/file.cpp',
  'io/field_reader.cpp',
  'io/document.cpp',
  'io/ply.cpp',
  'io/bvh.cpp',
  'io/rig_file.cpp',
  'io/skeleton_file.cpp',
  include_directories: lib_inc,
  dependencies: [ti_core_dep],
  pic: true)
ti_io_dep = declare_dependency(link_with: ti_io_lib, include_directories: lib_inc,
  dependencies: [ti_core_dep])

ti_studio_lib = static_library('ti_studio',
  'studio/performer_skeleton.cpp',
  'studio/bvh_motion.cpp',
  'studio/surface_nets.cpp',
  'studio/body.cpp',
  'studio/tai_chi.cpp',
  'studio/performer.cpp',
  'studio/studio_rig.cpp',
  'studio/room.cpp',
  'studio/rasterizer.cpp',
  'studio/cluster_renderer.cpp',
  'studio/studio.cpp',
  'studio/makehuman.cpp',
  'studio/surface_samples.cpp',
  'studio/board_motion.cpp',
  'studio/board_renderer.cpp',
  'studio/calibration_pose.cpp',
  'studio/source_files.cpp',
  'studio/frame_clock.cpp',
  include_directories: lib_inc,
  dependencies: [ti_core_dep, ti_io_dep],
  pic: true)
ti_studio_dep = declare_dependency(link_with: ti_studio_lib, include_directories: lib_inc,
  dependencies: [ti_core_dep, ti_io_dep])

# Stereo matching is the hot loop of every cluster: optimise it fully even in debug builds, and
# use the popcount instruction (every x86-64 processor since 2008 has it) for census costs.
stereo_args = ['-O3']
if host_machine.cpu_family() == 'x86_64' and cxx.has_argument('-mpopcnt')
  stereo_args += ['-mpopcnt']
endif
ti_stereo_lib = static_library('ti_stereo',
  'stereo/rectification.cpp',
  'stereo/background.cpp',
  'stereo/matcher.cpp',
  'stereo/trinocular.cpp',
  'stereo/depth_accuracy.cpp',
  'stereo/depth_view.cpp',
  cpp_args: stereo_args,
  include_directories: lib_inc,
  dependencies: [ti_core_dep],
  pic: true)
ti_stereo_dep = declare_dependency(link_with: ti_stereo_lib, include_directories: lib_inc,
  dependencies: [ti_core_dep])

# Rig calibration from chessboard captures: board detection, single-camera calibration, the
# bundle adjustment of the whole rig, comparison of rigs (docs/calibration.md).
ti_calibration_lib = static_library('ti_calibration',
  'calibration/projection.cpp',
  'calibration/board_detection.cpp',
  'calibration/bundle_adjustment.cpp',
  'calibration/rig_calibration.cpp',
  'calibration/rig_comparison.cpp',
  'calibration/board_capture.cpp',
  include_directories: lib_inc,
  dependencies: [ti_core_dep, ti_io_dep],
  pic: true)
ti_calibration_dep = declare_dependency(link_with: ti_calibration_lib,
  include_directories: lib_inc, dependencies: [ti_core_dep, ti_io_dep])

# Cluster capture: frame matching by time, plane repacking, IIDC GUIDs/trigger and the 1394 bus.
ti_capture_lib = static_library('ti_capture',
  'capture/frame_matching.cpp',
  'capture/cluster_stream.cpp',
  'capture/plane.cpp',
  'capture/iidc_config.cpp',
  'capture/iidc_bus.cpp',
  include_directories: lib_inc,
  dependencies: [ti_core_dep, dc1394_dep],
  pic: true)
ti_capture_dep = declare_dependency(link_with: ti_capture_lib, include_directories: lib_inc,
  dependencies: [ti_core_dep])

# Articulated skeletons for tracking: skeletons from BVH hierarchies (docs/skeleton-file.md),
# segmentation, the tracker.
ti_skeleton_lib = static_library('ti_skeleton',
  'skeleton/bvh_skeleton.cpp',
  'skeleton/segmentation.cpp',
  'skeleton/radii.cpp',
  'skeleton/calibration_start.cpp',
  'skeleton/closest_point_map.cpp',
  'skeleton/voxel_subsample.cpp',
  'skeleton/occupancy_grid.cpp',
  'skeleton/free_space.cpp',
  'skeleton/tracking_model.cpp',
  'skeleton/tracking_costs.cpp',
  'skeleton/limb_search.cpp',
  'skeleton/tracker.cpp',
  include_directories: lib_inc,
  dependencies: [ti_core_dep, ti_io_dep],
  pic: true)
ti_skeleton_dep = declare_dependency(link_with: ti_skeleton_lib, include_directories: lib_inc,
  dependencies: [ti_core_dep, ti_io_dep])

# Fusion of the clusters' depth maps into one cloud. PCL (the reference statistical outlier removal)
# is used in outliers_pcl.cpp only. Optimised fully even in debug builds: it runs on every fused frame.
pcl_filters_dep = dependency('pcl_filters', include_type: 'system')
ti_fusion_lib = static_library('ti_fusion',
  'fusion/back_projection.cpp',
  'fusion/radix_sort.cpp',
  'fusion/voxel_merge.cpp',
  'fusion/outliers.cpp',
  'fusion/outliers_pcl.cpp',
  'fusion/fusion.cpp',
  'fusion/frame_selection.cpp',
  cpp_args: ['-O3'],
  include_directories: lib_inc,
  dependencies: [ti_core_dep, pcl_filters_dep],
  pic: true)
ti_fusion_dep = declare_dependency(link_with: ti_fusion_lib, include_directories: lib_inc,
  dependencies: [ti_core_dep, pcl_filters_dep])

# Point splatting with a z-buffer from a virtual camera (the remote site's view, and the
# rendered-PSNR measure). Optimised fully even in debug builds: it runs on every shown frame.
ti_render_lib = static_library('ti_render',
  'render/view_camera.cpp',
  'render/splat_renderer.cpp',
  cpp_args: ['-O3'],
  include_directories: lib_inc,
  dependencies: [ti_core_dep],
  pic: true)
ti_render_dep = declare_dependency(link_with: ti_render_lib, include_directories: lib_inc,
  dependencies: [ti_core_dep])
# Measurements: distance to the true surface, cloud quality (D1 and colour PSNR, nearest-neighbour
# distances; nanoflann's k-d tree), rendered PSNR over six views.
nanoflann_dep = dependency('nanoflann', include_type: 'system')
ti_metrics_lib = static_library('ti_metrics',
  'metrics/surface_distance.cpp',
  'metrics/cloud_quality.cpp',
  'metrics/rendered_quality.cpp',
  'metrics/frame_quality.cpp',
  'metrics/fidelity.cpp',
  cpp_args: ['-O3'],
  include_directories: lib_inc,
  dependencies: [ti_core_dep, ti_render_dep, nanoflann_dep],
  pic: true)
ti_metrics_dep = declare_dependency(link_with: ti_metrics_lib, include_directories: lib_inc,
  dependencies: [ti_core_dep, ti_render_dep])

# Codecs: the lossless RLE + zlib coding of a cluster's depth and colour (the cluster link).
# The skeleton codec (byte I/O, PNG and JPEG coding of the grid maps, the link grids and their
# atlas, the bitstream, the encoder and decoder). Optimised fully even in debug builds: it runs on
# every frame.
ti_codec_lib = static_library('ti_codec',
  'codec/rgbd_rlez.cpp',
  'codec/byte_io.cpp',
  'codec/image_coding.cpp',
  'codec/link_grid.cpp',
  'codec/binary_coder.cpp',
  'codec/skel_bitstream.cpp',
  'codec/skel_model.cpp',
  'codec/skel_encoder.cpp',
  'codec/skel_decoder.cpp',
  'codec/skel_upsampling.cpp',
  'codec/rate_control.cpp',
  'codec/join_cache.cpp',
  'codec/frame_hub.cpp',
  cpp_args: ['-O3'],
  include_directories: lib_inc,
  dependencies: [ti_core_dep, ti_skeleton_dep, zlib_dep, turbojpeg_dep, png_dep],
  pic: true)
ti_codec_dep = declare_dependency(link_with: ti_codec_lib, include_directories: lib_inc,
  dependencies: [ti_core_dep, ti_skeleton_dep])

# The site link's protection: SRTP master keys and key files, SRTP and SRTCP over libsrtp
# (docs/security.md).
srtp_dep = dependency('libsrtp2')
ti_secure_lib = static_library('ti_secure',
  'secure/master_key.cpp',
  'secure/srtp_session.cpp',
  include_directories: lib_inc,
  dependencies: [srtp_dep],
  pic: true)
ti_secure_dep = declare_dependency(link_with: ti_secure_lib, include_directories: lib_inc)

# The RTP payload format of the skeleton codec (docs/rtp-payload.md).
ti_rtp_lib = static_library('ti_rtp',
  'rtp/skel_rtp.cpp',
  'rtp/pacing.cpp',
  'rtp/source_guard.cpp',
  'rtp/rtcp_guard.cpp',
  include_directories: lib_inc,
  dependencies: [ti_core_dep],
  pic: true)
ti_rtp_dep = declare_dependency(link_with: ti_rtp_lib, include_directories: lib_inc,
  dependencies: [ti_core_dep])

ti_gst_lib = static_library('ti_gst',
  'gst/calibration_string.cpp',
  'gst/caps.cpp',
  'gst/cloud_layout.cpp',
  'gst/cloud_buffer.cpp',
  'gst/pose_meta.cpp',
  'gst/skeleton_meta.cpp',
  'gst/meta_copy.cpp',
  'gst/skeleton_source.cpp',
  'gst/rtp_receiver.cpp',
  'gst/srtp_link.cpp',
  'gst/aggregator_time.cpp',
  'gst/input_matching.cpp',
  'gst/buffer_views.cpp',
  'gst/plane_memory.cpp',
  include_directories: lib_inc,
  dependencies: [ti_core_dep, ti_io_dep, ti_capture_dep, ti_skeleton_dep, gst_dep, gst_base_dep, gst_video_dep],
  pic: true)
ti_gst_dep = declare_dependency(link_with: ti_gst_lib, include_directories: lib_inc,
  dependencies: [ti_core_dep, ti_io_dep, ti_skeleton_dep, gst_dep, gst_base_dep, gst_video_dep])

# The synthetic studio's frames as GStreamer metadata (tistudiosrc): apart from ti_gst, so that
# what a real rig runs does not link the studio.
ti_gst_studio_lib = static_library('ti_gst_studio',
  'gst/studio_pose.cpp',
  include_directories: lib_inc,
  dependencies: [ti_gst_dep, ti_studio_dep],
  pic: true)
ti_gst_studio_dep = declare_dependency(link_with: ti_gst_studio_lib, include_directories: lib_inc,
  dependencies: [ti_gst_dep, ti_studio_dep])
