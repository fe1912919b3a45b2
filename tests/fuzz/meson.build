# libFuzzer targets; configure with clang (see docs/architecture.md, "Fuzzing").
fuzz_args = ['-fsanitize=fuzzer']
foreach name, deps : {'fuzz_ply': [ti_io_dep], 'fuzz_cloud_layout': [ti_gst_dep],
    'fuzz_bvh': [ti_studio_dep], 'fuzz_rgbd_rlez': [ti_codec_dep, zlib_dep],
    'fuzz_skel': [ti_codec_dep]}
  executable(name, name + '.cpp', dependencies: deps, cpp_args: fuzz_args, link_args: fuzz_args)
endforeach
