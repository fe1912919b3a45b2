#include "test_aggregator.h"

#define TI_TYPE_TEST_AGGREGATOR (ti_test_aggregator_get_type())
G_DECLARE_FINAL_TYPE(TiTestAggregator, ti_test_aggregator, TI, TEST_AGGREGATOR, GstAggregator)

struct _TiTestAggregator {
  GstAggregator parent;
  ti::test::AggregateFunction* aggregate;
  GstAggregatorPad* input;
};

G_DEFINE_TYPE(TiTestAggregator, ti_test_aggregator, GST_TYPE_AGGREGATOR)

static GstFlowReturn ti_test_aggregator_aggregate(GstAggregator* agg, gboolean timeout) {
  const ti::test::AggregateFunction& f = *TI_TEST_AGGREGATOR(agg)->aggregate;
  return f ? f(agg, timeout) : GST_FLOW_EOS;
}

static void ti_test_aggregator_finalize(GObject* object) {
  delete TI_TEST_AGGREGATOR(object)->aggregate;
  G_OBJECT_CLASS(ti_test_aggregator_parent_class)->finalize(object);
}

static void ti_test_aggregator_class_init(TiTestAggregatorClass* klass) {
  G_OBJECT_CLASS(klass)->finalize = ti_test_aggregator_finalize;
  GST_AGGREGATOR_CLASS(klass)->aggregate = ti_test_aggregator_aggregate;
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  g_autoptr(GstCaps) any = gst_caps_new_any();
  g_autoptr(GstCaps) out = gst_caps_from_string("test/x-report");
  gst_element_class_add_pad_template(
      element_class, gst_pad_template_new_with_gtype("sink", GST_PAD_SINK, GST_PAD_ALWAYS, any,
                                                     GST_TYPE_AGGREGATOR_PAD));
  gst_element_class_add_pad_template(
      element_class, gst_pad_template_new_with_gtype("src", GST_PAD_SRC, GST_PAD_ALWAYS, out,
                                                     GST_TYPE_AGGREGATOR_PAD));
  gst_element_class_set_static_metadata(element_class, "Test aggregator", "Test",
                                        "Runs a test's aggregate function",
                                        "The teleimmersion developers");
}

static void ti_test_aggregator_init(TiTestAggregator* self) {
  self->aggregate = new ti::test::AggregateFunction();
  GstPadTemplate* templ = gst_element_class_get_pad_template(GST_ELEMENT_GET_CLASS(self), "sink");
  self->input =
      GST_AGGREGATOR_PAD(g_object_new(GST_TYPE_AGGREGATOR_PAD, "name", "sink", "direction",
                                      GST_PAD_SINK, "template", templ, nullptr));
  gst_element_add_pad(GST_ELEMENT(self), GST_PAD(self->input));
}

namespace ti::test {

GstElement* make_test_aggregator(AggregateFunction aggregate) {
  auto* self = TI_TEST_AGGREGATOR(g_object_new(TI_TYPE_TEST_AGGREGATOR, nullptr));
  *self->aggregate = std::move(aggregate);
  return GST_ELEMENT(self);
}

GstAggregatorPad* test_aggregator_input(GstElement* element) {
  return TI_TEST_AGGREGATOR(element)->input;
}

}  // namespace ti::test
