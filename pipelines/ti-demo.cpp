// ti-demo: the project's main job, run by the README's first command.
//
// Two sites on this machine, two processes, over UDP on 127.0.0.1 with RTCP:
//
// Site A (a second process of this program, pipelines/ti-demo-site-a.cpp) films the synthetic
// studio's performer with all 12 clusters of the virtual rig (12 x tistudiosrc), computes every
// cluster's depth and colour (12 x titrinocular, which first learn the empty studio from 10
// frames; or the studio's true depth with --truth), fuses them into one point cloud per frame
// (tifuse), writes the clouds as PLY files (tiplyenc), codes them with the skeleton codec
// (tiskelenc tracks the skeleton from the studio's first pose) and sends them with rtptiskelpay
// through rtpbin (AVPF, RTCP, and RFC 4588 retransmission with rtprtxsend).
//
// Site B (this process) receives them (rtpbin with a jitter buffer that asks for lost packets
// again, rtprtxreceive, rtptiskeldepay), decodes them (tiskeldec) and renders them (tirender).
// Only for the measurement, site A also sends its fused clouds over TCP: site B pairs each
// decoded cloud with the original of the same frame number, measures the rendered PSNR
// (ticompare) and, on every --fidelity-every-th frame, the fidelity of both to the performer's
// true surface (site B poses its own copy of the performer at the time site A sends), writes a
// video with the original (left) and the decoded performer (right) side by side, shown in a window
// too when a display exists. It prints, every second, the frames decoded, the bit rate, the
// compression ratio, the PSNR, the fidelity and the latency from the encoder's input at site A to
// the decoder's output at site B, and ends with a summary of both sites.
//
// Usage: ti-demo [--frames N] [--out DIR] [--width W] [--motion FILE.bvh] [--body B] [--seed S]
//                [--truth] [--residual-level L | --bitrate KBPS] [--key-frame-interval K]
//                [--port P] [--loss F]
//                [--latency MS] [--max-freeze MS] [--no-rtx] [--fidelity-every N]
//                [--key-file FILE [--suite SUITE] | --insecure] [--rekey-delay MS]
//
// The site link is SRTP and SRTCP (docs/security.md): by default with a fresh random key that
// site B makes for the run and site A reads from a file of the run's own; --key-file FILE for a
// key the user manages; --insecure sends in the clear. SIGHUP makes both sites read the key file
// again (a fresh key is renewed first): a key roll-over that loses no frame, each site sending
// with the new key --rekey-delay ms (default 5000) after reading it.
#include <gst/gst.h>
#include <signal.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "ti-demo.h"

int main(int argc, char** argv) {
#if defined(__GLIBC__)
  // Blocks of 256 kB and more (clouds, images, pose samples) straight from the system and back
  // to it when freed. glibc raises this threshold whenever such a block is freed, and from then
  // on they come from its heaps, which a long run fragments: resident memory grew by about 2 MB
  // a minute at both sites without this, and stays flat with it (scripts/soak.sh).
  mallopt(M_MMAP_THRESHOLD, 256 * 1024);
#endif
  // SIGHUP is for the key roll-over (ti-demo-key.h), taken by a thread of its own: blocked in
  // every other thread, which inherit this mask.
  sigset_t hangup;
  sigemptyset(&hangup);
  sigaddset(&hangup, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &hangup, nullptr);
  gst_init(&argc, &argv);
  ti::demo::Options o;
  if (!ti::demo::parse_options(argc, argv, o))
    return 2;
  if (o.site_a)
    return ti::demo::run_site_a(o);
  return ti::demo::run_site_b(o, argv[0]);
}
