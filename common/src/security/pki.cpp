// Making and checking a PKI with OpenSSL's libcrypto (docs/security.md, "Files" and
// "Errors"): EC P-256 keys, X.509 certificates, S/MIME signed documents in the form
// `openssl smime -sign -text` writes and Cyclone DDS's access control plugin reads
// (PKCS7_verify with PKCS7_TEXT against the permissions CA).
#include "teleop/security/pki.hpp"

#include <fcntl.h>
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/rand.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>

#include "documents.hpp"
#include "teleop/util/file_input.hpp"

namespace teleop::security {
namespace {

namespace fs = std::filesystem;

struct Free {
  void operator()(X509* p) const noexcept { X509_free(p); }
  void operator()(EVP_PKEY* p) const noexcept { EVP_PKEY_free(p); }
  void operator()(BIO* p) const noexcept { BIO_free_all(p); }
  void operator()(PKCS7* p) const noexcept { PKCS7_free(p); }
  void operator()(X509_STORE* p) const noexcept { X509_STORE_free(p); }
  void operator()(X509_STORE_CTX* p) const noexcept { X509_STORE_CTX_free(p); }
  void operator()(X509_EXTENSION* p) const noexcept { X509_EXTENSION_free(p); }
};
using X509Ptr = std::unique_ptr<X509, Free>;
using KeyPtr = std::unique_ptr<EVP_PKEY, Free>;
using BioPtr = std::unique_ptr<BIO, Free>;
using Pkcs7Ptr = std::unique_ptr<PKCS7, Free>;
using StorePtr = std::unique_ptr<X509_STORE, Free>;
using StoreCtxPtr = std::unique_ptr<X509_STORE_CTX, Free>;
using ExtPtr = std::unique_ptr<X509_EXTENSION, Free>;

std::int64_t clock_s() { return static_cast<std::int64_t>(std::time(nullptr)); }

std::string openssl_error() {
  const unsigned long e = ERR_get_error();
  ERR_clear_error();
  if (e == 0) return "unknown OpenSSL error";
  char buf[256];
  ERR_error_string_n(e, buf, sizeof buf);
  return buf;
}

// Credentials are a few kB; a larger file is not one.
constexpr std::size_t kMaxCredentialBytes = std::size_t{1} << 20;

std::string read_whole(const std::string& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) throw SecurityError(file, "missing (no such file)");
  try {
    return util::read_regular_file(file, "credential file", kMaxCredentialBytes);
  } catch (const std::runtime_error& e) {
    // "<path>: <reason>": the reason alone, the path goes into SecurityError::file().
    const std::string w = e.what();
    const std::string prefix = file + ": ";
    throw SecurityError(file, w.rfind(prefix, 0) == 0 ? w.substr(prefix.size()) : w);
  }
}

// Modes of what pki init writes: a key is its owner's alone from the first byte; the
// certificates and the signed documents are public, and nobody else may change them.
constexpr mode_t kSecretMode = 0600, kPublicMode = 0644, kDirMode = 0700;

// Creates `file` anew with `mode` from the first byte (docs/security.md, "Files"): the mode goes
// to open(2), so a umask can only narrow it, never widen it, and no chmod afterwards leaves a
// window in which another user opens the key (issue 22: 11 of 30 keys read that way). O_EXCL
// and O_NOFOLLOW: never into an existing file or through a link planted in its place.
void write_whole(const std::string& file, const std::string& data, mode_t mode) {
  std::error_code ec;
  fs::remove(file, ec);
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, mode);
  if (fd < 0) throw SecurityError(file, std::string("cannot be created: ") + std::strerror(errno));
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = errno;
      ::close(fd);
      throw SecurityError(file, std::string("cannot be written: ") + std::strerror(err));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0)
    throw SecurityError(file, std::string("cannot be written: ") + std::strerror(errno));
}

// `dir` as a directory only its owner can enter (kDirMode): made so by mkdir(2) if new (its
// parents as the umask says), tightened with chmod if it exists (pki init and export own it).
void make_private_dir(const fs::path& dir) {
  std::error_code ec;
  if (dir.has_parent_path()) fs::create_directories(dir.parent_path(), ec);
  if (::mkdir(dir.c_str(), kDirMode) != 0 && errno != EEXIST)
    throw SecurityError(dir.string(),
                        std::string("cannot create the directory: ") + std::strerror(errno));
  if (!fs::is_directory(dir, ec)) throw SecurityError(dir.string(), "not a directory");
  if (::chmod(dir.c_str(), kDirMode) != 0)
    throw SecurityError(dir.string(),
                        std::string("cannot be made private (chmod 700): ") + std::strerror(errno));
}

std::string mode_text(mode_t m) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04o", static_cast<unsigned>(m & 07777));
  return buf;
}

// A private key any other user can read or change is refused, as OpenSSH refuses one ("UNPROTECTED
// PRIVATE KEY FILE", sshkey_perm_ok: any group or other bit); docs/security.md, "Key hygiene".
void check_key_mode(const std::string& file) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) return;  // reported as missing by whoever reads it
  if ((st.st_mode & 077) == 0) return;
  throw SecurityError(file, "the private key is accessible by others (mode " +
                                mode_text(st.st_mode) +
                                "); refused, as OpenSSH refuses such a key: chmod 600 " + file);
}

// A directory of credentials others can write is refused (as sshd's StrictModes refuses a
// group- or world-writable ~/.ssh): whoever can write it can swap the CA certificates or the key.
void check_dir_mode(const std::string& dir) {
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0 || (st.st_mode & 022) == 0) return;
  throw SecurityError(dir, "the directory is writable by others (mode " + mode_text(st.st_mode) +
                               "): anybody could replace the certificates or the key in it; "
                               "chmod go-w " +
                               dir + " (pki init makes it 0700)");
}

BioPtr mem_bio(const std::string& s) {
  return BioPtr(BIO_new_mem_buf(s.data(), static_cast<int>(s.size())));
}

std::string bio_string(BIO* b) {
  char* p = nullptr;
  const long n = BIO_get_mem_data(b, &p);
  return n > 0 ? std::string(p, static_cast<std::size_t>(n)) : std::string();
}

X509Ptr load_cert(const std::string& file) {
  const std::string pem = read_whole(file);
  BioPtr b = mem_bio(pem);
  X509Ptr x(PEM_read_bio_X509(b.get(), nullptr, nullptr, nullptr));
  ERR_clear_error();
  if (!x) throw SecurityError(file, "not a PEM certificate");
  return x;
}

KeyPtr load_key(const std::string& file) {
  const std::string pem = read_whole(file);
  BioPtr b = mem_bio(pem);
  KeyPtr k(PEM_read_bio_PrivateKey(b.get(), nullptr, nullptr, nullptr));
  ERR_clear_error();
  if (!k) throw SecurityError(file, "not a PEM private key (or it is encrypted)");
  return k;
}

std::string name_string(const X509_NAME* n) {
  BioPtr b(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(b.get(), n, 0, XN_FLAG_RFC2253);
  return bio_string(b.get());
}
std::string subject_string(X509* x) { return name_string(X509_get_subject_name(x)); }

std::string asn1_time_string(const ASN1_TIME* t) {
  std::tm tm{};
  if (t == nullptr || ASN1_TIME_to_tm(t, &tm) != 1) return "?";
  return detail::xml_time(static_cast<std::int64_t>(timegm(&tm)));
}

// Keeps the earlier of e and (t, file): what expires first.
void earliest(Expiry& e, std::int64_t t, const std::string& file) {
  if (e.file.empty() || t < e.not_after_s) e = {t, file};
}
void earliest(Expiry& e, const ASN1_TIME* t, const std::string& file) {
  std::tm tm{};
  if (t != nullptr && ASN1_TIME_to_tm(t, &tm) == 1)
    earliest(e, static_cast<std::int64_t>(timegm(&tm)), file);
}

// ---- making ---------------------------------------------------------------------------

void add_ext(X509* x, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx(&ctx, issuer, x, nullptr, nullptr, 0);
  ExtPtr e(X509V3_EXT_conf_nid(nullptr, &ctx, nid, value));
  if (!e || X509_add_ext(x, e.get(), -1) != 1)
    throw SecurityError("(certificate)", "cannot add an extension: " + openssl_error());
}

KeyPtr new_key() {
  // EC P-256: one of the two key types Cyclone DDS's authentication plugin accepts (the
  // other is RSA 2048), and the cheaper one in the handshake.
  KeyPtr k(EVP_EC_gen("P-256"));
  if (!k) throw SecurityError("(key)", "cannot generate an EC P-256 key: " + openssl_error());
  return k;
}

// issuer == nullptr: self-signed (a CA).
X509Ptr new_cert(EVP_PKEY* key, const std::string& cn, X509* issuer, EVP_PKEY* issuer_key,
                 std::int64_t nb, std::int64_t na, bool ca) {
  X509Ptr x(X509_new());
  if (!x) throw SecurityError("(certificate)", openssl_error());
  X509_set_version(x.get(), 2);
  std::uint64_t serial = 0;
  if (RAND_bytes(reinterpret_cast<unsigned char*>(&serial), sizeof serial) != 1)
    throw SecurityError("(certificate)", "no random serial: " + openssl_error());
  ASN1_INTEGER_set_uint64(X509_get_serialNumber(x.get()), serial >> 1);
  ASN1_TIME_set(X509_getm_notBefore(x.get()), static_cast<time_t>(nb));
  ASN1_TIME_set(X509_getm_notAfter(x.get()), static_cast<time_t>(na));
  X509_set_pubkey(x.get(), key);
  X509_NAME* name = X509_get_subject_name(x.get());
  // O first, CN last: printed RFC 2253 style (most specific first) as "CN=<cn>,O=teleop",
  // the <subject_name> of the permissions (security::subject_of).
  X509_NAME_add_entry_by_txt(name, "O", MBSTRING_ASC,
                             reinterpret_cast<const unsigned char*>("teleop"), -1, -1, 0);
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC,
                             reinterpret_cast<const unsigned char*>(cn.c_str()), -1, -1, 0);
  X509_set_issuer_name(x.get(), issuer ? X509_get_subject_name(issuer) : name);
  X509* iss = issuer ? issuer : x.get();
  if (ca) {
    add_ext(x.get(), iss, NID_basic_constraints, "critical,CA:TRUE");
    // digitalSignature as well: the permissions CA signs the S/MIME documents itself.
    add_ext(x.get(), iss, NID_key_usage, "critical,keyCertSign,cRLSign,digitalSignature");
  } else {
    add_ext(x.get(), iss, NID_basic_constraints, "critical,CA:FALSE");
    add_ext(x.get(), iss, NID_key_usage, "critical,digitalSignature,keyAgreement");
  }
  add_ext(x.get(), iss, NID_subject_key_identifier, "hash");
  if (issuer) add_ext(x.get(), iss, NID_authority_key_identifier, "keyid:always");
  if (X509_sign(x.get(), issuer_key ? issuer_key : key, EVP_sha256()) == 0)
    throw SecurityError("(certificate)", "cannot sign: " + openssl_error());
  return x;
}

std::string cert_pem(X509* x) {
  BioPtr b(BIO_new(BIO_s_mem()));
  PEM_write_bio_X509(b.get(), x);
  return bio_string(b.get());
}
std::string key_pem(EVP_PKEY* k) {
  BioPtr b(BIO_new(BIO_s_mem()));
  PEM_write_bio_PrivateKey(b.get(), k, nullptr, nullptr, 0, nullptr, nullptr);
  return bio_string(b.get());
}

struct CaFiles {
  std::string identity_cert, identity_key, permissions_cert, permissions_key;
};
CaFiles ca_files(const std::string& dir) {
  const fs::path d(dir);
  return {(d / "identity_ca.pem").string(), (d / "ca" / "identity_ca.key.pem").string(),
          (d / "permissions_ca.pem").string(), (d / "ca" / "permissions_ca.key.pem").string()};
}

// ---- checking -------------------------------------------------------------------------

// Why OpenSSL refused a chain, in words a user acts on.
std::string chain_problem(int err, X509* cert, const std::string& ca_file) {
  switch (err) {
    case X509_V_ERR_CERT_HAS_EXPIRED:
      return "the certificate has expired (not after " +
             asn1_time_string(X509_get0_notAfter(cert)) + ")";
    case X509_V_ERR_CERT_NOT_YET_VALID:
      return "the certificate is not valid yet (not before " +
             asn1_time_string(X509_get0_notBefore(cert)) + "; check this machine's clock)";
    case X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT_LOCALLY:
    case X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT:
    case X509_V_ERR_CERT_SIGNATURE_FAILURE:
    case X509_V_ERR_DEPTH_ZERO_SELF_SIGNED_CERT:
    case X509_V_ERR_SELF_SIGNED_CERT_IN_CHAIN:
      return "the certificate is not signed by the identity CA " + ca_file + " (it was issued by " +
             name_string(X509_get_issuer_name(cert)) + ")";
    default:
      return std::string("the certificate does not verify against ") + ca_file + ": " +
             X509_verify_cert_error_string(err);
  }
}

// Call after check_ca(ca, ...).
void check_chain(X509* cert, const std::string& cert_file, X509* ca, const std::string& ca_file,
                 std::int64_t now_s) {
  StorePtr store(X509_STORE_new());
  StoreCtxPtr ctx(X509_STORE_CTX_new());
  if (!store || !ctx || X509_STORE_add_cert(store.get(), ca) != 1 ||
      X509_STORE_CTX_init(ctx.get(), store.get(), cert, nullptr) != 1)
    throw SecurityError(cert_file, "cannot set up the verification: " + openssl_error());
  X509_STORE_CTX_set_time(ctx.get(), 0, static_cast<time_t>(now_s));
  if (X509_verify_cert(ctx.get()) == 1) return;
  // The CA's own validity was checked before (check_ca): what fails here is the certificate.
  const int err = X509_STORE_CTX_get_error(ctx.get());
  ERR_clear_error();
  throw SecurityError(cert_file, chain_problem(err, cert, ca_file));
}

void check_ca(X509* ca, const std::string& file, std::int64_t now_s) {
  const time_t now = static_cast<time_t>(now_s);
  if (X509_cmp_time(X509_get0_notAfter(ca), const_cast<time_t*>(&now)) <= 0)
    throw SecurityError(file, "the CA certificate has expired (not after " +
                                  asn1_time_string(X509_get0_notAfter(ca)) + ")");
  if (X509_cmp_time(X509_get0_notBefore(ca), const_cast<time_t*>(&now)) >= 0)
    throw SecurityError(file, "the CA certificate is not valid yet (not before " +
                                  asn1_time_string(X509_get0_notBefore(ca)) + ")");
}

// The signed document's content, if `file` is S/MIME signed by `ca` and unchanged.
std::string verified_content(const std::string& file, X509* ca, const std::string& ca_file,
                             const char* what) {
  const std::string smime = read_whole(file);
  BioPtr in = mem_bio(smime);
  BIO* bcont_raw = nullptr;
  Pkcs7Ptr p7(SMIME_read_PKCS7(in.get(), &bcont_raw));
  BioPtr bcont(bcont_raw);
  ERR_clear_error();
  if (!p7)
    throw SecurityError(file, std::string("not an S/MIME signed ") + what +
                                  " document (sign it with teleop pki init or openssl smime "
                                  "-sign -text)");
  // Once without checking who signed: tells an edited document from a re-signed one.
  const std::string detached = bcont ? bio_string(bcont.get()) : std::string();
  {
    BioPtr content = detached.empty() ? BioPtr() : mem_bio(detached);
    BioPtr out(BIO_new(BIO_s_mem()));
    if (PKCS7_verify(p7.get(), nullptr, nullptr, content.get(), out.get(),
                     PKCS7_TEXT | PKCS7_NOVERIFY) != 1) {
      ERR_clear_error();
      throw SecurityError(file, std::string("the ") + what +
                                    " document was changed after it was signed (its signature "
                                    "does not match the content)");
    }
  }
  StorePtr store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca);
  BioPtr content = detached.empty() ? BioPtr() : mem_bio(detached);
  BioPtr out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content.get(), out.get(), PKCS7_TEXT) != 1) {
    ERR_clear_error();
    std::string signer = "an unknown certificate";
    if (STACK_OF(X509)* signers = PKCS7_get0_signers(p7.get(), nullptr, 0)) {
      if (sk_X509_num(signers) > 0) signer = subject_string(sk_X509_value(signers, 0));
      sk_X509_free(signers);
    }
    ERR_clear_error();
    throw SecurityError(file, std::string("the ") + what + " document is signed by " + signer +
                                  ", not by the permissions CA " + ca_file);
  }
  return bio_string(out.get());
}

}  // namespace

std::string smime_sign(const std::string& content, const std::string& ca_cert_file,
                       const std::string& ca_key_file) {
  X509Ptr cert = load_cert(ca_cert_file);
  KeyPtr key = load_key(ca_key_file);
  BioPtr in = mem_bio(content);
  const int flags = PKCS7_TEXT | PKCS7_DETACHED | PKCS7_STREAM;
  Pkcs7Ptr p7(PKCS7_sign(cert.get(), key.get(), nullptr, in.get(), flags));
  BioPtr out(BIO_new(BIO_s_mem()));
  if (!p7 || SMIME_write_PKCS7(out.get(), p7.get(), in.get(), flags) != 1)
    throw SecurityError(ca_cert_file, "cannot S/MIME sign: " + openssl_error());
  return bio_string(out.get());
}

void issue_identity(const std::string& dir, const std::string& identity,
                    const std::vector<TopicAccess>& access, std::int64_t not_before_s,
                    std::int64_t not_after_s, int domain_min, int domain_max) {
  const CaFiles ca = ca_files(dir);
  X509Ptr id_ca = load_cert(ca.identity_cert);
  KeyPtr id_ca_key = load_key(ca.identity_key);
  const IdentityFiles f = identity_files(dir, identity);
  KeyPtr key = new_key();
  X509Ptr cert =
      new_cert(key.get(), identity, id_ca.get(), id_ca_key.get(), not_before_s, not_after_s, false);
  write_whole(f.private_key, key_pem(key.get()), kSecretMode);
  write_whole(f.identity_certificate, cert_pem(cert.get()), kPublicMode);
  const std::string xml =
      permissions_xml(identity, access, not_before_s, not_after_s, domain_min, domain_max);
  const std::string xml_file = (fs::path(dir) / (identity + ".permissions.xml")).string();
  write_whole(xml_file, xml, kPublicMode);
  write_whole(f.permissions, smime_sign(xml, ca.permissions_cert, ca.permissions_key), kPublicMode);
}

namespace {
std::string device_namespace_file(const std::string& dir) {
  return (fs::path(dir) / "device_namespace").string();
}
}  // namespace

std::string pki_device_namespace(const std::string& dir) {
  const std::string file = device_namespace_file(dir);
  std::error_code ec;
  if (!fs::exists(file, ec)) return kDefaultDeviceNamespace;
  std::string ns = read_whole(file);
  while (!ns.empty() && (ns.back() == '\n' || ns.back() == '\r')) ns.pop_back();
  if (ns.empty() || ns.front() != '/')
    throw SecurityError(file, "not a ROS 2 namespace (\"/\" or /name[/name…]): \"" + ns + "\"");
  return ns;
}

std::vector<std::string> init_pki(const std::string& dir, const PkiOptions& o) {
  if (o.pairs < 1) throw SecurityError(dir, "--pairs must be at least 1");
  if (!(o.days > 0) || !(o.ca_days >= o.days))
    throw SecurityError(dir, "the validity must be positive, the CAs' at least the identities'");
  make_private_dir(dir);
  make_private_dir(fs::path(dir) / "ca");
  // Certificates start a minute early: a peer whose clock is slightly behind accepts them.
  const std::int64_t now = o.now_s >= 0 ? o.now_s : clock_s();
  const std::int64_t nb = now - 60;
  const auto secs = [](double days) { return static_cast<std::int64_t>(days * 86400.0); };
  const std::int64_t valid = o.valid_seconds > 0 ? o.valid_seconds : secs(o.days);
  if (valid > secs(o.ca_days)) throw SecurityError(dir, "the identities would outlive the CAs");
  const CaFiles ca = ca_files(dir);
  // A random tag in the CAs' names tells one PKI's CAs from another's in every message.
  std::uint32_t tag_bits = 0;
  if (RAND_bytes(reinterpret_cast<unsigned char*>(&tag_bits), sizeof tag_bits) != 1)
    throw SecurityError(dir, "no random bytes: " + openssl_error());
  char tag[16];
  std::snprintf(tag, sizeof tag, " %08x", tag_bits);
  for (const auto& [cert_file, key_file, cn] :
       {std::tuple{ca.identity_cert, ca.identity_key, "teleop identity CA" + std::string(tag)},
        std::tuple{ca.permissions_cert, ca.permissions_key,
                   "teleop permissions CA" + std::string(tag)}}) {
    KeyPtr k = new_key();
    X509Ptr c = new_cert(k.get(), cn, nullptr, nullptr, nb, now + secs(o.ca_days), true);
    write_whole(key_file, key_pem(k.get()), kSecretMode);
    write_whole(cert_file, cert_pem(c.get()), kPublicMode);
  }
  const std::string gov = governance_xml(o.data, o.domain_min, o.domain_max);
  write_whole((fs::path(dir) / "governance.xml").string(), gov, kPublicMode);
  write_whole((fs::path(dir) / "governance.p7s").string(),
              smime_sign(gov, ca.permissions_cert, ca.permissions_key), kPublicMode);
  write_whole(device_namespace_file(dir), o.device_namespace + "\n", kPublicMode);
  std::vector<std::string> ids;
  for (int p = 0; p < o.pairs; ++p) {
    ids.push_back(leader_identity(static_cast<std::uint32_t>(p)));
    ids.push_back(follower_identity(static_cast<std::uint32_t>(p)));
    ids.push_back(device_identity("leader", static_cast<std::uint32_t>(p)));
    ids.push_back(device_identity("follower", static_cast<std::uint32_t>(p)));
  }
  ids.push_back(kChannelIdentity);
  ids.push_back(kMonitorIdentity);
  ids.push_back(kRecorderIdentity);
  for (const std::string& id : ids)
    issue_identity(dir, id, access_of(id, o.pairs, o.device_namespace), nb, now + valid,
                   o.domain_min, o.domain_max);
  return ids;
}

Expiry check_identity(const IdentityFiles& f, const std::string& identity,
                      const std::vector<TopicAccess>& needed, const CheckOptions& o) {
  const std::int64_t now = o.now_s >= 0 ? o.now_s : clock_s();
  std::set<std::string> dirs;
  for (const std::string& file : {f.identity_ca, f.identity_certificate, f.private_key,
                                  f.permissions_ca, f.governance, f.permissions}) {
    (void)read_whole(file);  // missing files first, all named in the same way
    dirs.insert(fs::absolute(file).parent_path().string());
  }
  for (const std::string& d : dirs) check_dir_mode(d);
  check_key_mode(f.private_key);
  Expiry expiry;
  X509Ptr id_ca = load_cert(f.identity_ca);
  check_ca(id_ca.get(), f.identity_ca, now);
  X509Ptr cert = load_cert(f.identity_certificate);
  check_chain(cert.get(), f.identity_certificate, id_ca.get(), f.identity_ca, now);
  earliest(expiry, X509_get0_notAfter(id_ca.get()), f.identity_ca);
  earliest(expiry, X509_get0_notAfter(cert.get()), f.identity_certificate);
  const std::string subject = subject_string(cert.get());
  if (subject != subject_of(identity))
    throw SecurityError(f.identity_certificate, "the certificate is for " + subject +
                                                    ", this program is " + subject_of(identity));
  KeyPtr key = load_key(f.private_key);
  const int type = EVP_PKEY_get_base_id(key.get());
  if (!(type == EVP_PKEY_EC || (type == EVP_PKEY_RSA && EVP_PKEY_get_bits(key.get()) == 2048)))
    throw SecurityError(f.private_key,
                        "a key type Cyclone DDS does not accept (EC P-256 or RSA 2048 only)");
  if (X509_check_private_key(cert.get(), key.get()) != 1) {
    ERR_clear_error();
    throw SecurityError(f.private_key,
                        "the private key does not match the certificate " + f.identity_certificate);
  }
  X509Ptr perm_ca = load_cert(f.permissions_ca);
  check_ca(perm_ca.get(), f.permissions_ca, now);
  earliest(expiry, X509_get0_notAfter(perm_ca.get()), f.permissions_ca);
  const std::string gov =
      verified_content(f.governance, perm_ca.get(), f.permissions_ca, "governance");
  if (const std::string p = detail::governance_problem(gov, o.domain, false); !p.empty())
    throw SecurityError(f.governance, p);
  const std::string perms =
      verified_content(f.permissions, perm_ca.get(), f.permissions_ca, "permissions");
  std::int64_t grant_end = 0;
  if (const std::string p =
          detail::permissions_problem(perms, subject, needed, o.domain, o.exact, now, &grant_end);
      !p.empty())
    throw SecurityError(f.permissions, p);
  earliest(expiry, grant_end, f.permissions);
  return expiry;
}

std::string expiry_warning(const Expiry& e, double until_s, const std::string& what,
                           std::int64_t now_s) {
  if (e.file.empty() || static_cast<double>(e.not_after_s) >= until_s) return "";
  const double now = static_cast<double>(now_s >= 0 ? now_s : clock_s());
  char in[64];
  std::snprintf(in, sizeof in, "%.0f s", static_cast<double>(e.not_after_s) - now);
  return e.file + ": expires at " + detail::xml_time(e.not_after_s) + " (in " + in +
         "), before the end of " + what +
         ": no peer accepts it in a handshake after that, and Cyclone DDS ends every match "
         "of the participant then (renew it: teleop pki renew)";
}

namespace {
// The identities in dir (any of their three files present) and the number of pairs their
// names imply (the channel serves pairs 0..pairs-1).
std::set<std::string> identities_in(const std::string& dir, int& pairs, std::error_code& ec) {
  std::set<std::string> ids;
  pairs = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    std::string id;
    for (const std::string suffix : {".cert.pem", ".key.pem", ".permissions.p7s"})
      if (n.size() > suffix.size() &&
          n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0)
        id = n.substr(0, n.size() - suffix.size());
    if (id.empty()) continue;
    ids.insert(id);
    for (const char* r : {"leader-", "follower-"})
      if (id.rfind(r, 0) == 0) {
        try {
          pairs = std::max(pairs, std::stoi(id.substr(std::strlen(r))) + 1);
        } catch (const std::exception&) {
          // Not a number: access_of names it.
        }
      }
  }
  return ids;
}
}  // namespace

void renew_identity(const std::string& dir, const std::string& identity, double days,
                    std::int64_t now_s) {
  std::error_code ec;
  int pairs = 0;
  (void)identities_in(dir, pairs, ec);
  if (ec) throw SecurityError(dir, "cannot be listed: " + ec.message());
  const std::int64_t now = now_s >= 0 ? now_s : clock_s();
  issue_identity(dir, identity, access_of(identity, std::max(pairs, 1), pki_device_namespace(dir)),
                 now - 60, now + static_cast<std::int64_t>(days * 86400.0));
}

std::vector<std::string> check_pki(const std::string& dir, std::vector<std::string>& checked,
                                   std::int64_t now_s, std::vector<std::string>* warnings,
                                   std::int64_t warn_within_s) {
  const std::int64_t now = now_s >= 0 ? now_s : clock_s();
  std::vector<std::string> problems;
  int pairs = 0;
  std::error_code ec;
  // An identity is there if any of its three files is: a missing one is then reported.
  const std::set<std::string> ids = identities_in(dir, pairs, ec);
  if (ec) {
    problems.push_back(dir + ": cannot be listed: " + ec.message());
    return problems;
  }
  if (ids.empty()) problems.push_back(dir + ": no identity certificates (*.cert.pem)");
  // The directories and the CA keys (an identity's own key: check_identity).
  const auto record = [&](auto&& check) {
    try {
      check();
    } catch (const SecurityError& e) {
      problems.push_back(e.what());
    }
  };
  record([&] { check_dir_mode(dir); });
  record([&] { check_dir_mode((fs::path(dir) / "ca").string()); });
  const CaFiles ca = ca_files(dir);
  for (const std::string& key : {ca.identity_key, ca.permissions_key})
    record([&] { check_key_mode(key); });
  // The CAs and the governance, once.
  const IdentityFiles shared = identity_files(dir, "");
  try {
    X509Ptr id_ca = load_cert(shared.identity_ca);
    check_ca(id_ca.get(), shared.identity_ca, now);
    X509Ptr perm_ca = load_cert(shared.permissions_ca);
    check_ca(perm_ca.get(), shared.permissions_ca, now);
    const std::string gov =
        verified_content(shared.governance, perm_ca.get(), shared.permissions_ca, "governance");
    if (const std::string p = detail::governance_problem(gov, -1, true); !p.empty())
      problems.push_back(shared.governance + ": " + p);
  } catch (const SecurityError& e) {
    problems.push_back(e.what());
  }
  std::string ns = kDefaultDeviceNamespace;
  record([&] { ns = pki_device_namespace(dir); });
  for (const std::string& id : ids) {
    checked.push_back(id);
    try {
      CheckOptions co;
      co.exact = true;
      co.now_s = now;
      const Expiry e = check_identity(identity_files(dir, id), id, access_of(id, pairs, ns), co);
      char horizon[48];
      std::snprintf(horizon, sizeof horizon, "the next %.4g h", warn_within_s / 3600.0);
      const std::string w =
          expiry_warning(e, static_cast<double>(now + warn_within_s), horizon, now);
      // A CA that expires first would be named once per identity: once is enough.
      if (warnings != nullptr && !w.empty() &&
          std::find(warnings->begin(), warnings->end(), w) == warnings->end())
        warnings->push_back(w);
    } catch (const SecurityError& e) {
      problems.push_back(e.what());
    }
  }
  return problems;
}

void export_identity(const std::string& dir, const std::string& identity, const std::string& out) {
  const IdentityFiles f = identity_files(dir, identity);
  make_private_dir(out);
  for (const std::string& file : {f.identity_ca, f.permissions_ca, f.governance,
                                  f.identity_certificate, f.private_key, f.permissions})
    write_whole((fs::path(out) / fs::path(file).filename()).string(), read_whole(file),
                file == f.private_key ? kSecretMode : kPublicMode);
}

}  // namespace teleop::security
