// The teleimmersion plugin: registers every element. Nothing here touches hardware.
#include <gst/gst.h>

#include "elements.h"

static gboolean plugin_init(GstPlugin* plugin) {
  gboolean ok = FALSE;
  ok |= GST_ELEMENT_REGISTER(tiplyenc, plugin);
  ok |= GST_ELEMENT_REGISTER(tiplydec, plugin);
  ok |= GST_ELEMENT_REGISTER(tistudiosrc, plugin);
  ok |= GST_ELEMENT_REGISTER(titrinocular, plugin);
  ok |= GST_ELEMENT_REGISTER(tirgbdview, plugin);
  ok |= GST_ELEMENT_REGISTER(tirgbdenc, plugin);
  ok |= GST_ELEMENT_REGISTER(tirgbddec, plugin);
  ok |= GST_ELEMENT_REGISTER(ticlustermux, plugin);
  ok |= GST_ELEMENT_REGISTER(ticlusterdemux, plugin);
  ok |= GST_ELEMENT_REGISTER(tidragonflysrc, plugin);
  ok |= GST_ELEMENT_REGISTER(tifuse, plugin);
  ok |= GST_ELEMENT_REGISTER(ticlusterlinksrc, plugin);
  ok |= GST_ELEMENT_REGISTER(ticlusterlinksink, plugin);
  ok |= GST_ELEMENT_REGISTER(tiskeltrack, plugin);
  ok |= GST_ELEMENT_REGISTER(tiskelenc, plugin);
  ok |= GST_ELEMENT_REGISTER(tiskeldec, plugin);
  ok |= GST_ELEMENT_REGISTER(tirender, plugin);
  ok |= GST_ELEMENT_REGISTER(ticompare, plugin);
  ok |= GST_ELEMENT_REGISTER(rtptiskelpay, plugin);
  ok |= GST_ELEMENT_REGISTER(rtptiskeldepay, plugin);
  ok |= GST_ELEMENT_REGISTER(rtptiskelguard, plugin);
  ok |= GST_ELEMENT_REGISTER(rtptiskelrtcpguard, plugin);
  ok |= GST_ELEMENT_REGISTER(tisrtpenc, plugin);
  ok |= GST_ELEMENT_REGISTER(tisrtpdec, plugin);
  ok |= GST_TYPE_FIND_REGISTER(ply, plugin);
  return ok;
}

GST_PLUGIN_DEFINE(GST_VERSION_MAJOR, GST_VERSION_MINOR, teleimmersion,
                  "Tele-immersion capture, skeleton-based point cloud compression and streaming",
                  plugin_init, TI_VERSION, "LGPL", "teleimmersion", TI_ORIGIN)
