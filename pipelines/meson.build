# The main job (README's first command).
# Two processes of one program: site B (ti-demo-site-b.cpp, its report in ti-demo-report.cpp)
# starts site A (ti-demo-site-a.cpp); the command line in ti-demo-options.cpp.
ti_demo = executable('ti-demo', 'ti-demo.cpp', 'ti-demo-options.cpp', 'ti-demo-site-b.cpp',
  'ti-demo-report.cpp', 'ti-demo-site-a.cpp', 'ti-demo-key.cpp',
  dependencies: [gst_dep, gst_app_dep, ti_gst_dep, ti_gst_studio_dep, ti_studio_dep, ti_metrics_dep,
    ti_secure_dep],
  install: true)

# The embedding example (docs/embedding.md): a receiving site inside an application, clouds and
# skeletons from an appsink.
ti_receive = executable('ti-receive', 'ti-receive.cpp',
  dependencies: [gst_dep, gst_app_dep, ti_gst_dep],
  install: true)

# One site's stream to many viewers (docs/serving.md): RTSP with gst-rtsp-server, the browser
# viewer page (web/) and its WebSocket stream with libsoup.
gst_rtsp_server_dep = dependency('gstreamer-rtsp-server-1.0', version: gst_req)
soup_dep = dependency('libsoup-3.0')
ti_serve = executable('ti-serve', 'ti-serve.cpp', 'ti-serve-rtsp.cpp', 'ti-serve-web.cpp',
  cpp_args: ['-DTI_WEB_ROOT="' + (meson.project_source_root() / 'web') + '"',
    '-DTI_PLUGIN_DIR="' + (meson.project_build_root() / 'plugins') + '"'],
  dependencies: [gst_dep, gst_app_dep, gst_video_dep, gst_rtsp_server_dep, soup_dep,
    ti_codec_dep],
  install: true)

# Rig calibration from a chessboard capture (docs/calibration.md).
ti_calibrate = executable('ti-calibrate', 'ti-calibrate.cpp',
  dependencies: [ti_calibration_dep, ti_studio_dep],
  install: true)
