// Registration declarations of every element of the teleimmersion plugin.
#pragma once

#include <gst/gst.h>

G_BEGIN_DECLS

GST_ELEMENT_REGISTER_DECLARE(tiplyenc);
GST_ELEMENT_REGISTER_DECLARE(tiplydec);
GST_ELEMENT_REGISTER_DECLARE(tistudiosrc);
GST_ELEMENT_REGISTER_DECLARE(titrinocular);
GST_ELEMENT_REGISTER_DECLARE(tirgbdview);
GST_ELEMENT_REGISTER_DECLARE(ticlustermux);
GST_ELEMENT_REGISTER_DECLARE(ticlusterdemux);
GST_ELEMENT_REGISTER_DECLARE(tidragonflysrc);
GST_ELEMENT_REGISTER_DECLARE(tifuse);
GST_TYPE_FIND_REGISTER_DECLARE(ply);

G_END_DECLS
