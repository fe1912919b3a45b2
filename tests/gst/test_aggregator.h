// A GstAggregator for the tests of lib/gst's aggregator helpers: one always input "sink" (any
// caps), an output of test/x-report, and an aggregate() that runs the test's function on the
// aggregator's thread.
#pragma once

#include <gst/base/gstaggregator.h>
#include <gst/gst.h>

#include <functional>

namespace ti::test {

using AggregateFunction = std::function<GstFlowReturn(GstAggregator* agg, bool timeout)>;

// A new test aggregator (a floating reference); without `aggregate` it ends at once.
GstElement* make_test_aggregator(AggregateFunction aggregate = {});
GstAggregatorPad* test_aggregator_input(GstElement* element);

}  // namespace ti::test
