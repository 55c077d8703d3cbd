// core/config/sha256.hpp — SHA-256 of strings and files through OpenSSL's EVP interface.
#pragma once
#include <string>

namespace seqalloc {
std::string sha256_hex(const std::string& data);
std::string sha256_file_hex(const std::string& path);  // throws std::runtime_error when unreadable
}  // namespace seqalloc
