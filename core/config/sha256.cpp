#include "core/config/sha256.hpp"

#include <openssl/evp.h>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <vector>

#include "seqalloc/input_file.hpp"

namespace seqalloc {
namespace {
std::string to_hex(const unsigned char* md, unsigned int len) {
    static const char* digits = "0123456789abcdef";
    std::string out(2 * len, '0');
    for (unsigned int i = 0; i < len; ++i) {
        out[2 * i] = digits[md[i] >> 4];
        out[2 * i + 1] = digits[md[i] & 15];
    }
    return out;
}

class Digest {
public:
    Digest() : ctx_(EVP_MD_CTX_new(), &EVP_MD_CTX_free) {
        if (!ctx_ || EVP_DigestInit_ex(ctx_.get(), EVP_sha256(), nullptr) != 1)
            throw std::runtime_error("sha256: cannot initialise OpenSSL digest");
    }
    // A copy of `from`'s state (its digest so far) in this context.
    void copy_from(const EVP_MD_CTX* from) {
        if (EVP_MD_CTX_copy_ex(ctx_.get(), from) != 1)
            throw std::runtime_error("sha256: cannot copy OpenSSL digest");
    }
    EVP_MD_CTX* release() { return ctx_.release(); }
    void update(const void* data, std::size_t n) { EVP_DigestUpdate(ctx_.get(), data, n); }
    std::string hex() {
        unsigned char md[EVP_MAX_MD_SIZE];
        unsigned int len = 0;
        EVP_DigestFinal_ex(ctx_.get(), md, &len);
        return to_hex(md, len);
    }

private:
    std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx_;
};
}  // namespace

std::string sha256_hex(const std::string& data) {
    Digest d;
    d.update(data.data(), data.size());
    return d.hex();
}

std::string sha256_file_hex(const std::string& path) {
    InputFile in = InputFile::open(path);  // a FIFO would block, a device never end
    if (!in.ok()) throw std::runtime_error(path + ": " + in.problem());
    Digest d;
    std::string buf;
    for (;;) {
        buf.clear();
        const long long got = in.read(buf, 1 << 16);
        if (got < 0) throw std::runtime_error(path + ": " + in.problem());
        if (got == 0) break;
        d.update(buf.data(), buf.size());
    }
    return d.hex();
}
Sha256Prefix::Sha256Prefix(std::string_view prefix) {
    Digest d;
    d.update(prefix.data(), prefix.size());
    ctx_ = d.release();
}

Sha256Prefix::~Sha256Prefix() {
    EVP_MD_CTX_free(ctx_);
}

std::string Sha256Prefix::hex(std::string_view suffix) const {
    thread_local Digest d;  // reused: copying a state into it allocates nothing
    d.copy_from(ctx_);
    d.update(suffix.data(), suffix.size());
    return d.hex();
}
}  // namespace seqalloc
