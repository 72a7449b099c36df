# Sourced by the bag players: rosbag play's arguments with the replay slowed STM_REPLAY_SLOWDOWN times
# (scripts/sanitize.sh sets it: a sanitizer build runs several times slower than the CPU budget the tests'
# rates were chosen for, and its checks are of what the stages compute, not of keeping up).
# Fills the array play_args from "$@".
play_args=()
slow=${STM_REPLAY_SLOWDOWN:-1}
have_rate=0
for a in "$@"; do
  case "$a" in
    --rate=*) play_args+=("--rate=$(awk -v r="${a#--rate=}" -v s="$slow" 'BEGIN { print r / s }')"); have_rate=1 ;;
    *) play_args+=("$a") ;;
  esac
done
if [ "$have_rate" = 0 ] && [ "$slow" != 1 ]; then play_args+=("--rate=$(awk -v s="$slow" 'BEGIN { print 1 / s }')"); fi
