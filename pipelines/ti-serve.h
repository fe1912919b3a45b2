// ti-serve: one site's skeleton stream to many viewers, over RTSP (gst-rtsp-server) and to web
// pages (libsoup's HTTP and WebSocket server). The parts: the hub (lib/codec/frame_hub.h) fans
// the coded frames out to every viewer, each joining at once from the join cache; the source
// (ti-serve.cpp) is a live studio site or a recording; ti-serve-rtsp.cpp and ti-serve-web.cpp
// are the two kinds of viewers. docs/serving.md says how to use it.
#pragma once

#include <gst/gst.h>

#include <memory>
#include <string>

#include "codec/frame_hub.h"

namespace ti::serve {

struct Options {
  std::string address = "127.0.0.1";  // where both servers listen
  int rtsp_port = 8554;
  int http_port = 8080;  // 0: no web server
  long frames = 0;       // stop after this many frames (0: run until interrupted)
  std::string replay;    // a recording (gdppay of application/x-ti-skel) instead of the studio
  std::string web_root;  // the viewer page's files
  // The live studio site.
  bool stereo = false;  // titrinocular depth instead of the studio's true depth
  int width = 320;
  int residual_level = 25;
  int key_interval = 15;
  int bitrate_kbps = 0;
  bool quiet = false;
};

// The hub and its viewers (lib/codec/frame_hub.h); a viewer's kind() is "rtsp" or "web".
using Viewer = codec::StreamViewer;
using FrameHub = codec::FrameHub;

// RTSP: serves the hub at rtsp://ADDRESS:PORT/site. Returns false (with a message) when the
// server cannot listen.
bool start_rtsp(const Options& options, const std::shared_ptr<FrameHub>& hub, std::string& error);
// HTTP and WebSocket: the page at http://ADDRESS:PORT/ and the stream at /stream.
bool start_web(const Options& options, const std::shared_ptr<FrameHub>& hub, std::string& error);

}  // namespace ti::serve
