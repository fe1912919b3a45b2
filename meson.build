project('teleimmersion', 'cpp', 'c',
  version: '0.1.0',
  license: 'LGPL-2.1-or-later',
  meson_version: '>= 1.0',
  default_options: [
    'cpp_std=c++20',
    'warning_level=2',
    'buildtype=debugoptimized',
    'b_ndebug=if-release',
  ])

cxx = meson.get_compiler('cpp')

gst_req = '>= 1.22'
gst_dep = dependency('gstreamer-1.0', version: gst_req)
gst_base_dep = dependency('gstreamer-base-1.0', version: gst_req)
gst_video_dep = dependency('gstreamer-video-1.0', version: gst_req)
gst_rtp_dep = dependency('gstreamer-rtp-1.0', version: gst_req)
gst_app_dep = dependency('gstreamer-app-1.0', version: gst_req)
gst_check_dep = dependency('gstreamer-check-1.0', version: gst_req, required: get_option('tests'))
# Third-party headers are included as system headers so that their own
# warnings do not drown ours.
eigen_dep = dependency('eigen3', include_type: 'system')
opencv_dep = dependency('opencv4', include_type: 'system')
pcl_io_dep = dependency('pcl_io', include_type: 'system')
zlib_dep = dependency('zlib')
turbojpeg_dep = dependency('libturbojpeg')
png_dep = dependency('libpng')
# IIDC (IEEE 1394) cameras: the bus check and trigger set-up of tidragonflysrc.
dc1394_dep = dependency('libdc1394-2', include_type: 'system')
gtest_dep = dependency('gtest', main: false, required: get_option('tests'))
gmock_dep = dependency('gmock', required: get_option('tests'))
benchmark_dep = dependency('benchmark', required: get_option('benchmarks'))

gnome = import('gnome')

add_project_arguments('-DGST_USE_UNSTABLE_API', language: 'cpp')

plugin_install_dir = get_option('libdir') / 'gstreamer-1.0'

subdir('lib')
subdir('plugins')
subdir('pipelines')
if get_option('tests').allowed()
  subdir('tests')
endif
if get_option('fuzzing')
  subdir('tests/fuzz')
endif
