# The main job (README's first command).
ti_demo = executable('ti-demo', 'ti-demo.cpp',
  dependencies: [gst_dep, ti_gst_dep, ti_studio_dep, ti_metrics_dep],
  install: true)
