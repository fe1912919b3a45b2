# The teleimmersion GStreamer plugin: thin elements around lib/.
ti_enums = gnome.mkenums_simple('ti-enums', sources: ['ply/tiplyformat.h', 'studio/tistudioenums.h',
  'stereo/titrinocularenums.h', 'capture/ticaptureenums.h', 'codec/ticodecenums.h',
  'skeleton/tiskeletonenums.h', 'fusion/tilinkenums.h'])

plugin_args = [
  '-DTI_VERSION="@0@"'.format(meson.project_version()),
  '-DTI_ORIGIN="@0@"'.format(get_option('package-origin')),
  '-DPACKAGE="teleimmersion"',
]

gstteleimmersion = shared_module('gstteleimmersion',
  'plugin.cpp',
  'ply/gsttiplyenc.cpp',
  'ply/gsttiplydec.cpp',
  'ply/plytypefind.cpp',
  'studio/gsttistudiosrc.cpp',
  'stereo/gsttitrinocular.cpp',
  'stereo/gsttirgbdview.cpp',
  'capture/gstticlustermux.cpp',
  'capture/gstticlusterdemux.cpp',
  'capture/gsttidragonflysrc.cpp',
  'fusion/gsttifuse.cpp',
  'fusion/gstticlusterlinksrc.cpp',
  'fusion/gstticlusterlinksink.cpp',
  'fusion/cluster_link.cpp',
  'codec/gsttirgbdenc.cpp',
  'codec/gsttirgbddec.cpp',
  'codec/gsttiskelenc.cpp',
  'codec/gsttiskeldec.cpp',
  'skeleton/gsttiskeltrack.cpp',
  'render/gsttirender.cpp',
  'render/gstticompare.cpp',
  'rtp/gstrtptiskelpay.cpp',
  'rtp/gstrtptiskeldepay.cpp',
  'rtp/gstrtptiskelguard.cpp',
  'rtp/gstrtptiskelrtcpguard.cpp',
  ti_enums,
  cpp_args: plugin_args,
  include_directories: include_directories('.', 'ply', 'studio', 'stereo', 'capture', 'codec',
    'skeleton', 'fusion'),
  dependencies: [ti_gst_dep, ti_gst_studio_dep, ti_studio_dep, ti_stereo_dep, ti_capture_dep, ti_fusion_dep, ti_codec_dep, ti_skeleton_dep,
    ti_render_dep, ti_metrics_dep, ti_rtp_dep, ti_secure_dep,
    gst_dep, gst_base_dep, gst_video_dep, gst_rtp_dep, dependency('gio-2.0')],
  install: true,
  install_dir: plugin_install_dir)

plugin_build_dir = meson.current_build_dir()
