# The main job (README's first command).
ti_demo = executable('ti-demo', 'ti-demo.cpp',
  dependencies: [ti_gst_dep, gst_dep, dependency('gstreamer-app-1.0', version: gst_req)],
  install: true)
