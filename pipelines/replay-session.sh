#!/bin/sh
# Plays back a session recorded by pipelines/site-receiver.sh (TI_RECORD=FILE): the coded frames
# as the receiver got them (GStreamer data protocol, gdppay), decoded again and shown.
#
# Usage: pipelines/replay-session.sh FILE
# Environment: TI_SINK, what shows the decoded clouds (default: tirender ! videoconvert !
# autovideosink). GST_PLUGIN_PATH must point at the plugin (e.g. build/plugins).
set -eu
file=${1:?usage: replay-session.sh FILE}
sink=${TI_SINK:-tirender show-skeleton=true ! videoconvert ! autovideosink}
# shellcheck disable=SC2086 # the sink is meant to split into words
exec gst-launch-1.0 filesrc location="$file" ! gdpdepay ! tiskeldec ! $sink
