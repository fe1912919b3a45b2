# Sourced by the tests that run pipelines/site-sender.sh and site-receiver.sh: the site link's
# key (pipelines/site-key.sh), a fresh one in the test's directory $out, exported as TI_KEY_FILE
# for both sites. A test that runs the link in the clear sets TI_INSECURE=1 before.
if [ "${TI_INSECURE:-0}" != 1 ]; then
  (umask 077; head -c 30 /dev/urandom | base64 > "$out/site.key")
  TI_KEY_FILE="$out/site.key"
  export TI_KEY_FILE
fi
