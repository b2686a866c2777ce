# deploy/docker/fastdds-profile.sh: sourced (`. /etc/teleop/fastdds-profile.sh`) by each
# service's command in the compose files, with TELEOP_TRANSPORT set to that program's
# --transport (docs/deploy.md, "docker-compose demos"). For fastdds it fills in
# config/dds/fastdds-lan.xml with scripts/dds-profile (the image's /etc/teleop/dds-profile)
# as on a machine of its own (docs/deploy.md, step 3) and points TELEOP_FASTDDS_PROFILES at the copy: OWN_IP is this container's address (its hostname's line
# in /etc/hosts, which Docker writes), the peers are the fixed addresses .11, .12, .13 of the
# demo's subnet (leader, channel, follower of pair 0). A second pair's containers (.14, .15 in
# the two-pairs demo) have the channel among those peers; the channel learns their addresses
# from their announcements. For cyclonedds it does nothing (CYCLONEDDS_URI is set already).
# POSIX sh: the image has no bash requirement.
if [ "$TELEOP_TRANSPORT" = fastdds ]; then
  own=$(awk -v h="$(cat /etc/hostname)" '$2 == h { print $1; exit }' /etc/hosts)
  [ -n "$own" ] || { echo "no address of $(cat /etc/hostname) in /etc/hosts" >&2; exit 3; }
  /etc/teleop/dds-profile config/dds/fastdds-lan.xml /tmp/teleop-fastdds.xml "OWN_IP=$own" \
      "LEADER_IP=$TELEOP_SUBNET.11" "CHANNEL_IP=$TELEOP_SUBNET.12" "FOLLOWER_IP=$TELEOP_SUBNET.13" ||
      exit 3
  export TELEOP_FASTDDS_PROFILES=/tmp/teleop-fastdds.xml
fi
