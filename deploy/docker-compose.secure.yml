# Demo "secure" (docs/deploy.md, "docker-compose demos"; docs/security.md): the paper demo
# with DDS Security, each container holding only its own identity. An override of
# docker-compose.yml:
#
#   teleop pki init pki --pairs 1
#   teleop pki export pki leader-0 keys/leader      # the same for channel, follower-0
#   TELEOP_KEYS=$PWD/keys docker-compose -f docker-compose.yml -f docker-compose.secure.yml up
#
# (scripts/compose-demo secure does all of it and checks what each container mounts.)
# Each service mounts TELEOP_KEYS/<role> (the six files `teleop pki export` writes: the two
# CA certificates, the signed governance and permissions, its own certificate and key) at
# /etc/teleop/pki, read-only, and nothing else of the PKI: no CA key, no other key.
version: "2.4"

services:
  teleop-leader:
    environment:
      TELEOP_SECURITY: /etc/teleop/pki
    volumes:
      - "${TELEOP_KEYS:-../out/keys}/leader:/etc/teleop/pki:ro"
  teleop-channel:
    environment:
      TELEOP_SECURITY: /etc/teleop/pki
    volumes:
      - "${TELEOP_KEYS:-../out/keys}/channel:/etc/teleop/pki:ro"
  teleop-follower:
    environment:
      TELEOP_SECURITY: /etc/teleop/pki
    volumes:
      - "${TELEOP_KEYS:-../out/keys}/follower:/etc/teleop/pki:ro"
