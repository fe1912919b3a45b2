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

# Rig calibration from a chessboard capture (docs/calibration.md).
ti_calibrate = executable('ti-calibrate', 'ti-calibrate.cpp',
  dependencies: [ti_calibration_dep, ti_studio_dep],
  install: true)
