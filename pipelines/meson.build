# The main job (README's first command).
ti_demo = executable('ti-demo', 'ti-demo.cpp',
  dependencies: [gst_dep, opencv_dep],
  install: true)
