# Plain C++ libraries (no GStreamer), then lib/gst, the only one that uses GStreamer.
lib_inc = include_directories('.')

ti_core_lib = static_library('ti_core',
  'core/point_cloud.cpp',
  'core/rgbd_frame.cpp',
  'core/camera.cpp',
  'core/rig.cpp',
  'core/ply.cpp',
  'core/skeleton.cpp',
  'core/file.cpp',
  include_directories: lib_inc,
  dependencies: [eigen_dep, opencv_dep],
  pic: true)
ti_core_dep = declare_dependency(link_with: ti_core_lib, include_directories: lib_inc,
  dependencies: [eigen_dep, opencv_dep])

ti_studio_lib = static_library('ti_studio',
  'studio/performer_skeleton.cpp',
  'studio/bvh.cpp',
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
  include_directories: lib_inc,
  dependencies: [ti_core_dep],
  pic: true)
ti_studio_dep = declare_dependency(link_with: ti_studio_lib, include_directories: lib_inc,
  dependencies: [ti_core_dep])

ti_gst_lib = static_library('ti_gst',
  'gst/calibration_string.cpp',
  'gst/caps.cpp',
  'gst/cloud_layout.cpp',
  'gst/cloud_buffer.cpp',
  'gst/pose_meta.cpp',
  include_directories: lib_inc,
  dependencies: [ti_core_dep, gst_dep, gst_base_dep],
  pic: true)
ti_gst_dep = declare_dependency(link_with: ti_gst_lib, include_directories: lib_inc,
  dependencies: [ti_core_dep, gst_dep, gst_base_dep])
