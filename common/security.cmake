# DDS Security's credentials (docs/security.md): the identities and permissions of a
# deployment, making a PKI and checking one before a participant is created. OpenSSL's
# libcrypto does the cryptography. On transport for the topic names only (header constants).
teleop_layer(security AREAS security DEPS teleop::transport teleop::util
  PRIVATE_LIBS OpenSSL::Crypto)
target_include_directories(teleop_security PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/security)
