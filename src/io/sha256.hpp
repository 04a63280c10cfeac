#pragma once
/// @file sha256.hpp
/// SHA-256 through OpenSSL's libcrypto (EVP, Debian libssl-dev): the run record holds the hash
/// of the CSV written beside it (docs/output.md, "The run record and its CSV"). Tested against
/// the FIPS 180-4 / NIST example vectors (tests/test_record_hash.cpp).

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

struct evp_md_ctx_st;  // OpenSSL's EVP_MD_CTX, kept out of this header

namespace tcpfinger {

/// Incremental SHA-256: Update() any number of times, then Digest() or HexDigest() once.
/// Throws std::runtime_error if libcrypto fails (out of memory).
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void Update(std::string_view bytes);
  /// The 32-byte digest; the object must not be updated afterwards.
  std::array<std::uint8_t, 32> Digest();
  /// Digest() as 64 lower-case hex digits (as sha256sum prints it).
  std::string HexDigest();

 private:
  struct Free {
    void operator()(evp_md_ctx_st* ctx) const;
  };
  std::unique_ptr<evp_md_ctx_st, Free> ctx_;
};

/// The SHA-256 of `bytes` as 64 lower-case hex digits (as sha256sum prints it).
std::string Sha256Hex(std::string_view bytes);

}  // namespace tcpfinger
