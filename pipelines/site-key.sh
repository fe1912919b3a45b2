# Sourced by pipelines/site-sender.sh and site-receiver.sh: the site link's protection.
#
# The link is SRTP and SRTCP (tisrtpenc before each udpsink, tisrtpdec after each udpsrc;
# docs/security.md) with the master key in the file TI_KEY_FILE, the same file at both sites,
# readable by its owner only. Make one with
#   (umask 077; head -c 30 /dev/urandom | base64 > site.key)
# and copy it to the other site over a channel you trust (scp, a password manager); never put
# the key itself on a command line. TI_SUITE picks the suite (aes-cm-128-hmac-sha1-80, the
# default; aes-256-cm-hmac-sha1-80, aead-aes-128-gcm or aead-aes-256-gcm, whose key files hold
# 46, 28 and 44 bytes). Without TI_KEY_FILE the scripts refuse to start, unless TI_INSECURE=1,
# with which they send and receive in the clear, and say so.
#
# site_link SCRIPT sets, for the caller's gst-launch line:
#   protect_rtp, protect_rtcp    "tisrtpenc ... !" (or nothing in the clear), before a udpsink
#   unprotect_rtp, unprotect_rtcp  "tisrtpdec ... !" (or nothing), after a udpsrc
#   rtp_type, rtcp_type          the udpsrc caps' media types (application/x-srtp or x-rtp, ...)
site_link() {
  if [ -z "${TI_KEY_FILE:-}" ]; then
    if [ "${TI_INSECURE:-0}" != 1 ]; then
      echo "$1: no TI_KEY_FILE: the site link is encrypted and authenticated with SRTP." >&2
      echo "  Make a key file, the same at both sites:" >&2
      echo "    (umask 077; head -c 30 /dev/urandom | base64 > site.key)" >&2
      echo "  then TI_KEY_FILE=site.key $1 ... (docs/security.md)." >&2
      echo "  TI_INSECURE=1 sends in the clear instead." >&2
      exit 2
    fi
    echo "$1: TI_INSECURE=1: the site link is IN THE CLEAR, neither encrypted nor authenticated" >&2
    protect_rtp="" protect_rtcp="" unprotect_rtp="" unprotect_rtcp=""
    rtp_type=application/x-rtp rtcp_type=application/x-rtcp
    return 0
  fi
  case $TI_KEY_FILE in
    *[[:space:]\"\\]*) echo "$1: no spaces, quotes or backslashes in TI_KEY_FILE's path, please" >&2; exit 2 ;;
  esac
  [ -f "$TI_KEY_FILE" ] || { echo "$1: TI_KEY_FILE=$TI_KEY_FILE: no such file" >&2; exit 2; }
  suite=${TI_SUITE:-aes-cm-128-hmac-sha1-80}
  case $suite in
    aes-cm-128-hmac-sha1-80|aes-256-cm-hmac-sha1-80|aead-aes-128-gcm|aead-aes-256-gcm) ;;
    *) echo "$1: TI_SUITE=$suite is not an SRTP suite (docs/security.md)" >&2; exit 2 ;;
  esac
  key="key-file=$TI_KEY_FILE suite=$suite"
  protect_rtp="tisrtpenc name=srtp-out $key !"
  protect_rtcp="tisrtpenc name=srtcp-out $key !"
  unprotect_rtp="tisrtpdec name=srtp-in $key !"
  unprotect_rtcp="tisrtpdec name=srtcp-in $key !"
  rtp_type=application/x-srtp rtcp_type=application/x-srtcp
}
