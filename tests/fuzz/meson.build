# libFuzzer targets; configure with clang (docs/reliability.md, "Fuzzing"; scripts/fuzz.sh).
# Each target has its seeds in corpus/<target>/ and, where it helps, a dictionary <target>.dict.
fuzz_args = ['-fsanitize=fuzzer']
fuzz_targets = {
  'fuzz_ply': [ti_io_dep],
  'fuzz_cloud_layout': [ti_gst_dep],
  'fuzz_bvh': [ti_studio_dep],
  'fuzz_documents': [ti_io_dep, ti_studio_dep],
  'fuzz_calibration': [ti_gst_dep],
  'fuzz_rgbd_rlez': [ti_codec_dep, zlib_dep],
  'fuzz_rgbd_stream': [ti_codec_dep, zlib_dep],
  'fuzz_skel': [ti_codec_dep],
  'fuzz_skel_rtp': [ti_rtp_dep],
  'fuzz_guard': [ti_rtp_dep],
  'fuzz_srtp': [ti_secure_dep],
}
foreach name, deps : fuzz_targets
  executable(name, name + '.cpp', dependencies: deps, cpp_args: fuzz_args, link_args: fuzz_args)
endforeach

# Writes the seeds that come from the project's own writers (tests/fuzz/make_corpus.sh).
executable('make_seeds', 'make_seeds.cpp',
  dependencies: [ti_io_dep, ti_studio_dep, ti_gst_dep, ti_codec_dep, zlib_dep])
