# Tests: unit tests per lib folder (GoogleTest), element tests (GstHarness), plugin inspection and
# gst-launch pipeline tests. All run with G_DEBUG=fatal-criticals against the build tree's plugin
# and a private registry.
test_env = environment()
test_env.set('GST_PLUGIN_PATH', plugin_build_dir)
test_env.set('GST_REGISTRY', meson.current_build_dir() / 'registry.bin')
# The registry is scanned in a child process (GStreamer's default). Scanning in-process loads
# every plugin into the test, and a plugin built with -ffast-math switches the FPU to
# flush-to-zero, which turns the subnormal test values of the calibration round trip into 0.
test_env.set('G_DEBUG', 'fatal-criticals')
test_env.set('TI_SOURCE_ROOT', meson.project_source_root())

gtest_main_dep = dependency('gtest', main: true)
tests_inc = include_directories('.')

test_core = executable('test_core',
  'core/test_point_cloud.cpp',
  'core/test_camera.cpp',
  'core/test_rig.cpp',
  include_directories: tests_inc,
  dependencies: [ti_core_dep, gtest_main_dep])
test('core', test_core, env: test_env, suite: 'unit', protocol: 'gtest')

test_io = executable('test_io',
  'io/test_ply.cpp',
  'io/test_bvh.cpp',
  'io/test_rig_file.cpp',
  'io/test_skeleton_file.cpp',
  'io/test_document.cpp',
  include_directories: tests_inc,
  dependencies: [ti_io_dep, ti_studio_dep, gtest_main_dep])
test('io', test_io, env: test_env, suite: 'unit', protocol: 'gtest')

test_studio = executable('test_studio',
  'studio/test_studio.cpp',
  'studio/test_makehuman.cpp',
  'studio/test_bvh_motion.cpp',
  'studio/test_frame_clock.cpp',
  'studio/test_studio_source.cpp',
  include_directories: tests_inc,
  dependencies: [ti_studio_dep, gtest_main_dep])
test('studio', test_studio, env: test_env, suite: 'unit', protocol: 'gtest', timeout: 300)

test_calibration = executable('test_calibration',
  'calibration/test_calibration.cpp',
  include_directories: tests_inc,
  dependencies: [ti_calibration_dep, ti_studio_dep, gtest_main_dep])
test('calibration', test_calibration, env: test_env, suite: 'unit', protocol: 'gtest',
  timeout: 300)

test_stereo = executable('test_stereo',
  'stereo/test_stereo.cpp',
  include_directories: tests_inc,
  dependencies: [ti_stereo_dep, ti_studio_dep, gtest_main_dep])
test('stereo', test_stereo, env: test_env, suite: 'unit', protocol: 'gtest', timeout: 300)

test_skeleton = executable('test_skeleton',
  'skeleton/test_segmentation.cpp',
  'skeleton/test_radii.cpp',
  'skeleton/test_bvh_skeleton.cpp',
  'skeleton/test_tracker.cpp',
  'skeleton/test_occupancy_grid.cpp',
  'skeleton/test_free_space.cpp',
  'skeleton/test_refine.cpp',
  'skeleton/test_voxel_subsample.cpp',
  'skeleton/test_closest_point_map.cpp',
  'skeleton/test_calibration_start.cpp',
  include_directories: tests_inc,
  dependencies: [ti_skeleton_dep, ti_fusion_dep, ti_metrics_dep, ti_stereo_dep, ti_studio_dep, gtest_main_dep])
test('skeleton', test_skeleton, env: test_env, suite: 'unit', protocol: 'gtest', timeout: 300)

test_fusion = executable('test_fusion',
  'fusion/test_fusion.cpp',
  include_directories: tests_inc,
  dependencies: [ti_fusion_dep, ti_metrics_dep, ti_stereo_dep, ti_studio_dep, gtest_main_dep])
test('fusion', test_fusion, env: test_env, suite: 'unit', protocol: 'gtest', timeout: 300)
test_render = executable('test_render',
  'render/test_render.cpp',
  include_directories: tests_inc,
  dependencies: [ti_render_dep, gtest_main_dep])
test('render', test_render, env: test_env, suite: 'unit', protocol: 'gtest')

test_metrics = executable('test_metrics',
  'metrics/test_metrics.cpp',
  include_directories: tests_inc,
  dependencies: [ti_metrics_dep, gtest_main_dep])
test('metrics', test_metrics, env: test_env, suite: 'unit', protocol: 'gtest')

test_codec = executable('test_codec',
  'codec/test_rgbd_rlez.cpp',
  'codec/test_skel_codec.cpp',
  'codec/test_rate_control.cpp',
  'codec/test_join_cache.cpp',
  'codec/test_frame_hub.cpp',
  include_directories: tests_inc,
  dependencies: [ti_codec_dep, ti_stereo_dep, ti_studio_dep, zlib_dep, gtest_main_dep])
test('codec', test_codec, env: test_env, suite: 'unit', protocol: 'gtest', timeout: 300)

test_rtp = executable('test_rtp',
  'rtp/test_skel_rtp.cpp',
  'rtp/test_source_guard.cpp',
  include_directories: tests_inc,
  dependencies: [ti_rtp_dep, gtest_main_dep])
test('rtp', test_rtp, env: test_env, suite: 'unit', protocol: 'gtest')

test_secure = executable('test_secure',
  'secure/test_master_key.cpp',
  'secure/test_srtp_session.cpp',
  include_directories: tests_inc,
  dependencies: [ti_secure_dep, gtest_main_dep])
test('secure', test_secure, env: test_env, suite: 'unit', protocol: 'gtest')

test_capture = executable('test_capture',
  'capture/test_frame_matching.cpp',
  'capture/test_cluster_stream.cpp',
  'capture/test_plane.cpp',
  'capture/test_iidc_config.cpp',
  include_directories: tests_inc,
  dependencies: [ti_capture_dep, gtest_main_dep])
test('capture', test_capture, env: test_env, suite: 'unit', protocol: 'gtest')

test_gst = executable('test_gst',
  'gst_test_main.cpp',
  'gst/test_caps.cpp',
  'gst/test_cloud_layout.cpp',
  'gst/test_element_helpers.cpp',
  'gst/test_pads.cpp',
  'gst/test_aggregator.cpp',
  'gst/test_input_matching.cpp',
  'gst/test_plane_memory.cpp',
  'gst/test_studio_pose.cpp',
  dependencies: [ti_gst_dep, ti_gst_studio_dep, gst_check_dep, gtest_dep])
test('gst', test_gst, env: test_env, suite: 'unit', protocol: 'gtest')

gst_app_dep = dependency('gstreamer-app-1.0', version: gst_req)
# The element tests: one executable and one test per area (as tests/check/elements/*.c), so that
# one crash does not hide the rest. GStreamer's main and the harness (common/element_harness.h)
# are built once.
element_test_lib = static_library('element_test',
  'gst_test_main.cpp',
  'common/element_harness.cpp',
  include_directories: tests_inc,
  dependencies: [gst_dep, gst_app_dep, gst_check_dep, gtest_dep])
element_test_dep = declare_dependency(link_with: element_test_lib,
  include_directories: tests_inc,
  dependencies: [ti_gst_dep, ti_studio_dep, ti_stereo_dep, ti_codec_dep, ti_rtp_dep, ti_skeleton_dep,
    ti_metrics_dep, ti_secure_dep, gst_base_dep, gst_video_dep, gst_app_dep, gst_rtp_dep, gst_check_dep, gtest_dep])
element_tests = {
  'ply': {'sources': ['elements/test_ply_elements.cpp']},
  'studio': {'sources': ['elements/test_studio_src.cpp'], 'timeout': 300},
  'stereo': {'sources': ['elements/test_trinocular.cpp'], 'timeout': 120},
  'capture': {'sources': ['elements/test_cluster_mux.cpp', 'elements/test_cluster_demux.cpp',
    'elements/test_dragonfly_src.cpp']},
  'fusion': {'sources': ['elements/test_fuse.cpp'], 'timeout': 120},
  'rgbd-codec': {'sources': ['elements/test_rgbd_codec.cpp']},
  'skeleton': {'sources': ['elements/test_skel_track.cpp'], 'timeout': 300},
  'render': {'sources': ['elements/test_render.cpp', 'elements/test_compare.cpp']},
  'skel-codec': {'sources': ['elements/test_skel_codec.cpp']},
  'rtp': {'sources': ['elements/test_rtp_skel.cpp']},
  'srtp': {'sources': ['elements/test_srtp.cpp']},
}
foreach area, t : element_tests
  exe = executable('test_elements_' + area.underscorify(), t['sources'],
    dependencies: element_test_dep)
  test('elements-' + area, exe, env: test_env, suite: 'elements', protocol: 'gtest',
    depends: gstteleimmersion, timeout: t.get('timeout', 60))
endforeach

test_pcl_interop = executable('test_pcl_interop',
  'elements/test_pcl_interop.cpp',
  dependencies: [gst_dep, pcl_io_dep, gtest_dep])
test('pcl-interop', test_pcl_interop, env: test_env, suite: 'elements', protocol: 'gtest',
  depends: gstteleimmersion)

test('inspect', find_program('inspect_elements.sh'), args: ['tiplyenc', 'tiplydec', 'tistudiosrc',
    'titrinocular', 'tirgbdview', 'tirgbdenc', 'tirgbddec', 'ticlustermux', 'ticlusterdemux',
    'tidragonflysrc', 'tifuse', 'ticlusterlinksrc', 'ticlusterlinksink', 'tiskeltrack', 'tiskelenc', 'tiskeldec',
    'tirender', 'ticompare', 'rtptiskelpay', 'rtptiskeldepay', 'rtptiskelguard',
    'rtptiskelrtcpguard', 'tisrtpenc', 'tisrtpdec'],
  env: test_env, suite: 'elements', depends: gstteleimmersion)
# Alone, so that a loaded machine does not provoke gst-launch-1.0's quit-before-run race
# (see the script).
test('bad-ply', find_program('pipelines/bad_ply.sh'), env: test_env, suite: 'pipelines',
  depends: gstteleimmersion, timeout: 600, is_parallel: false)

clang_format = find_program('clang-format', required: false)
if clang_format.found()
  test('format', find_program('check_format.sh'), args: [meson.project_source_root()],
    suite: 'lint')
endif

test('studio-tiles', find_program('pipelines/studio_tiles.sh'), args: [meson.project_source_root()],
  env: test_env, suite: 'pipelines', depends: gstteleimmersion, timeout: 300)

test('board-capture', find_program('pipelines/board_capture.sh'),
  args: [meson.project_source_root(), ti_calibrate.full_path()],
  env: test_env, suite: 'pipelines', depends: [gstteleimmersion, ti_calibrate], timeout: 300)

test('studio-views', find_program('pipelines/studio_views.sh'), args: [meson.project_source_root()],
  env: test_env, suite: 'pipelines', depends: gstteleimmersion, timeout: 300)

test('depth-view', find_program('pipelines/depth_view.sh'), args: [meson.project_source_root()],
  env: test_env, suite: 'pipelines', depends: gstteleimmersion, timeout: 300)

# Two sites on 127.0.0.1 over RTP and RTCP: the receiver joins late, asks for a key frame, and
# the request reaches the sender's encoder as an RTCP PLI. Alone: it runs live at 15 frames/s.
test('rtp-sites', find_program('pipelines/rtp_sites.sh'), args: [meson.project_source_root()],
  env: test_env, suite: 'pipelines', depends: gstteleimmersion, timeout: 180, is_parallel: false)
# A stream of large key frames to a receiver with the default socket buffer: rtptiskelpay's
# pacing must bring every frame through. Alone: it runs in real time, and a busy machine would
# make the receiver the bottleneck.
test('rtp-pacing', find_program('pipelines/rtp_pacing.sh'),
  env: test_env, suite: 'pipelines', depends: gstteleimmersion, timeout: 120, is_parallel: false)
# The sender scripts end by themselves within 30 s of their last frame, with and without a
# receiver (scripts/ending-times.sh measures the figure). Alone: the senders run live.
test('sender-ending', find_program('pipelines/sender_ending.sh'), args: [meson.project_source_root()],
  env: test_env, suite: 'pipelines', depends: gstteleimmersion, timeout: 300, is_parallel: false)
# Both sites in one pipeline (pipelines/local-loop.sh).
test('local-loop', find_program('pipelines/local_loop.sh'), args: [meson.project_source_root()],
  env: test_env, suite: 'pipelines', depends: gstteleimmersion, timeout: 180, is_parallel: false)

# The site link protected with SRTP as a new user runs it: the main job under a forging sender,
# with what is on the wire captured (tcpdump), against a capture of the link in the clear.
test('srtp-link', find_program('pipelines/srtp_link.sh'), args: [meson.project_source_root(), ti_demo],
  env: test_env, suite: 'pipelines', depends: gstteleimmersion, timeout: 300, is_parallel: false)

test('embed', find_program('pipelines/embed.sh'), args: [meson.project_source_root(), ti_receive],
  env: test_env, suite: 'pipelines', depends: gstteleimmersion, timeout: 120, is_parallel: false)

test('record-replay', find_program('pipelines/record_replay.sh'), args: [meson.project_source_root()],
  env: test_env, suite: 'pipelines', depends: gstteleimmersion, timeout: 300)

# 13 processes on 127.0.0.1: 12 cluster senders and the fusion receiver, one sender killed.
test('distributed', find_program('pipelines/distributed.sh'), args: [meson.project_source_root()],
  env: test_env, suite: 'pipelines', depends: gstteleimmersion, timeout: 300)

# The same over SRT with a passphrase file: an open passphrase file and a wrong passphrase refused,
# the clouds identical to one-process fusion, a killed sender taken back. Alone: beside another
# test of this size on two cores, senders have ended their streams early (not yet understood).
test('srt-link', find_program('pipelines/srt_link.sh'), args: [meson.project_source_root()],
  env: test_env, suite: 'pipelines', depends: gstteleimmersion, timeout: 480, is_parallel: false)

# The same, one sender killed and started again: fusion goes on without it and takes it back
# (docs/reliability.md, the script prints the time it took).
test('sender-restart', find_program('faults/sender_restart.sh'), args: [meson.project_source_root()],
  env: test_env, suite: 'faults', depends: gstteleimmersion, timeout: 300)

# Faults on the site link (docs/reliability.md): a hostile sender in each of its modes while a
# real one sends, site A restarted, the port held when it starts; loss bursts, reordering and
# duplication through a relay, site B restarted. Short attacks here; the half-minute ones and the
# figures are tests/faults/site_faults.sh ROOT 30.
test('site-faults', find_program('faults/site_faults.sh'), args: [meson.project_source_root(), '3'],
  env: test_env, suite: 'faults', depends: gstteleimmersion, timeout: 300)
# The same attacks on a link in the clear: the guard alone keeps them out.
test('site-faults-clear', find_program('faults/site_faults.sh'),
  args: [meson.project_source_root(), '3', '2000', 'clear'],
  env: test_env, suite: 'faults', depends: gstteleimmersion, timeout: 300)
test('link-faults', find_program('faults/link_faults.sh'), args: [meson.project_source_root()],
  env: test_env, suite: 'faults', depends: gstteleimmersion, timeout: 300)

test('doc-reader', find_program('pipelines/doc_reader.sh'), args: [meson.project_source_root()],
  env: test_env, suite: 'pipelines', depends: gstteleimmersion)

# Every gst-launch-1.0 line of the element docs, README.md and docs/ parsed (not played), so that a
# renamed element or property cannot leave a stale example.
parse_launch = executable('parse_launch', 'docs/parse_launch.cpp', dependencies: [gst_dep])
test('launch-lines', find_program('docs/launch_lines.py'),
  args: [meson.project_source_root(), parse_launch.full_path()],
  env: test_env, suite: 'docs', depends: [gstteleimmersion, parse_launch])

# The Python example (docs/examples/receive.py) against live senders, its arrays checked against
# the C++ reader's (cloud_digest).
cloud_digest = executable('cloud_digest', 'docs/cloud_digest.cpp',
  dependencies: [ti_gst_dep, gst_app_dep, zlib_dep])
test('receive-example', find_program('docs/receive_example.sh'),
  args: [meson.project_source_root(), cloud_digest.full_path(), ti_serve.full_path()],
  env: test_env, suite: 'docs', depends: [gstteleimmersion, cloud_digest, ti_serve],
  timeout: 300)

test('serve-viewers', find_program('pipelines/serve_viewers.sh'),
  args: [meson.project_source_root(), ti_serve.full_path()],
  env: test_env, suite: 'pipelines', depends: [gstteleimmersion, ti_serve], timeout: 300)

# Benchmarks time things, so they are not tests: run them with `meson test -C build --benchmark`
# or directly (tests/bench/*.cpp say how).
if benchmark_dep.found()
  bench_ply = executable('bench_ply', 'bench/bench_ply.cpp',
    include_directories: tests_inc,
    dependencies: [ti_gst_dep, benchmark_dep])
  benchmark('ply', bench_ply, args: ['--benchmark_repetitions=5', '--benchmark_report_aggregates_only=true'])
  bench_srtp = executable('bench_srtp', 'bench/bench_srtp.cpp',
    dependencies: [ti_secure_dep, benchmark_dep])
  benchmark('srtp', bench_srtp, args: ['--benchmark_repetitions=5', '--benchmark_report_aggregates_only=true'])
  bench_studio = executable('bench_studio', 'bench/bench_studio.cpp',
    dependencies: [ti_studio_dep, gst_dep, benchmark_dep])
  bench_stereo = executable('bench_stereo', 'bench/bench_stereo.cpp',
    include_directories: tests_inc,
    dependencies: [ti_stereo_dep, ti_studio_dep, benchmark_dep])
  bench_fusion = executable('bench_fusion', 'bench/bench_fusion.cpp',
    include_directories: tests_inc,
    dependencies: [ti_fusion_dep, ti_metrics_dep, ti_stereo_dep, ti_studio_dep, benchmark_dep])
  benchmark('fusion', bench_fusion, env: test_env,
    args: ['--benchmark_repetitions=5', '--benchmark_report_aggregates_only=true'])
  bench_codec = executable('bench_codec', 'bench/bench_codec.cpp',
    include_directories: tests_inc,
    dependencies: [ti_codec_dep, ti_stereo_dep, ti_studio_dep, zlib_dep, benchmark_dep])
  benchmark('codec', bench_codec, env: test_env,
    args: ['--benchmark_repetitions=5', '--benchmark_report_aggregates_only=true'])
  bench_render = executable('bench_render', 'bench/bench_render.cpp',
    include_directories: tests_inc,
    dependencies: [ti_metrics_dep, ti_render_dep, ti_studio_dep, benchmark_dep])
  benchmark('render', bench_render, env: test_env,
    args: ['--benchmark_repetitions=5', '--benchmark_report_aggregates_only=true'])
  # The codec benchmark: every codec on the same studio frames, one table and a plot
  # (docs/benchmarks/); PCL's headers only in pcl_octree_codec.cpp.
  draco_dep = dependency('draco', include_type: 'system')
  pcl_io_compression_dep = dependency('pcl_io', include_type: 'system')
  bench_codecs = executable('bench_codecs', 'bench/bench_codecs.cpp',
    'bench/baselines/draco_codec.cpp', 'bench/baselines/pcl_octree_codec.cpp',
    'bench/baselines/rgbd_rlez_codec.cpp', 'bench/baselines/h264_codec.cpp',
    'bench/skeleton_codec.cpp',
    include_directories: [tests_inc, include_directories('bench')],
    dependencies: [ti_metrics_dep, ti_render_dep, ti_fusion_dep, ti_codec_dep, ti_skeleton_dep,
      ti_stereo_dep, ti_studio_dep, draco_dep, pcl_io_compression_dep, opencv_dep, gst_dep,
      gst_app_dep,
      gst_video_dep])
  bench_skel_codec = executable('bench_skel_codec', 'bench/bench_skel_codec.cpp',
    include_directories: tests_inc,
    dependencies: [ti_codec_dep, ti_skeleton_dep, ti_fusion_dep, ti_metrics_dep, ti_stereo_dep,
      ti_studio_dep])
  bench_skel_speed = executable('bench_skel_speed', 'bench/bench_skel_speed.cpp',
    include_directories: tests_inc,
    dependencies: [ti_codec_dep, ti_skeleton_dep, ti_fusion_dep, ti_metrics_dep, ti_stereo_dep,
      ti_studio_dep, benchmark_dep])
  benchmark('skel-speed', bench_skel_speed, env: test_env,
    args: ['--benchmark_repetitions=5', '--benchmark_report_aggregates_only=true'])
  bench_tracking = executable('bench_tracking', 'bench/bench_tracking.cpp',
    include_directories: tests_inc,
    dependencies: [ti_skeleton_dep, ti_fusion_dep, ti_metrics_dep, ti_stereo_dep, ti_studio_dep,
      benchmark_dep])
  bench_calibration_start = executable('bench_calibration_start',
    'bench/bench_calibration_start.cpp',
    include_directories: tests_inc,
    dependencies: [ti_skeleton_dep, ti_fusion_dep, ti_metrics_dep, ti_stereo_dep, ti_studio_dep])
  benchmark('tracking', bench_tracking, env: test_env,
    args: ['--benchmark_repetitions=3', '--benchmark_report_aggregates_only=true'])
  benchmark('stereo', bench_stereo, env: test_env,
    args: ['--benchmark_repetitions=5', '--benchmark_report_aggregates_only=true'])
  benchmark('studio', bench_studio, env: test_env, depends: gstteleimmersion,
    args: ['--benchmark_repetitions=5', '--benchmark_report_aggregates_only=true'])
endif

# Codec and transport latency and loss recovery (the site-to-site targets); a plain program.
bench_site_latency = executable('bench_site_latency', 'bench/bench_site_latency.cpp',
  dependencies: [ti_gst_dep, ti_secure_dep, gst_dep, gst_app_dep])
benchmark('site-latency', bench_site_latency, env: test_env, depends: gstteleimmersion,
  timeout: 900)

# The main job itself, small: two sites (two processes) over RTP on 127.0.0.1; site A's studio ->
# depth -> fusion -> PLY files (read back and checked) and -> encoder -> RTP; site B's RTP ->
# decoder -> measurement and the side-by-side video. Every frame must arrive and be measured.
test('demo', ti_demo,
  args: ['--frames', '8', '--port', '24400', '--no-window',
    '--out', meson.current_build_dir() / 'demo-test'],
  env: test_env, suite: 'pipelines', depends: gstteleimmersion, timeout: 300)
# The same with the studio's true depth and 5 % of the RTP packets dropped on purpose at site B:
# retransmissions and key frames must bring the picture back. The target is 300 ms, which
# tests/bench/bench_site_latency.cpp measures; a run that loses a key frame beyond repair stands
# still longer (up to 2.2 s seen), so the test allows 3 s of the 6 s stream (without
# retransmission the picture never comes back).
test('demo-loss', ti_demo,
  args: ['--frames', '90', '--truth', '--loss', '0.05', '--max-freeze', '3000', '--port', '24420',
    '--no-window', '--out', meson.current_build_dir() / 'demo-loss-test'],
  env: test_env, suite: 'pipelines', depends: gstteleimmersion, timeout: 300)

# The browser viewer's JavaScript decoder (web/skel-decoder.js) against tiskeldec, point by point,
# on two recordings of the synthetic studio (true depth at level 25; titrinocular depth under
# bitrate=300, the rate controller choosing the levels), and its refusal of malformed frames.
# Skipped without node or web/node_modules (npm install in web/), a failure when CI=true.
test('web-decoder', find_program('web/decoder_agrees.sh'), args: [meson.project_source_root()],
  env: test_env, suite: 'web', depends: gstteleimmersion, timeout: 180)

# The viewer page in headless Chromium from a live ti-serve: its statistics, a screenshot that
# shows the person, pause, orbit and zoom with the mouse.
test('web-viewer', find_program('web/web_viewer.sh'),
  args: [meson.project_source_root(), ti_serve.full_path(), meson.current_build_dir() / 'web-viewer'],
  env: test_env, suite: 'web', depends: [gstteleimmersion, ti_serve], timeout: 300,
  is_parallel: false)
