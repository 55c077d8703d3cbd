#include "model.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "seqalloc/input_file.hpp"

namespace seqalloc::dqn {

namespace {
constexpr char kMagic[8] = {'S', 'Q', 'D', 'Q', 'N', 'M', 'D', 'L'};

template <class T>
void put(std::string& s, const T& v) {
    s.append(reinterpret_cast<const char*>(&v), sizeof v);
}
template <class T>
T get(const std::string& s, std::size_t& at, const std::string& what) {
    if (s.size() - at < sizeof(T)) throw std::runtime_error(what + ": truncated model file");
    T v;
    std::memcpy(&v, s.data() + at, sizeof v);
    at += sizeof v;
    return v;
}
std::vector<int> parse_layers(const std::string& text, const std::string& what) {
    std::vector<int> out;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        int v = 0;
        const char* end = item.data() + item.size();
        const auto [stop, ec] = std::from_chars(item.data(), end, v);
        if (ec != std::errc() || stop != end || v <= 0 || v > 65536)
            throw std::runtime_error(what + ": bad layer shape '" + text + "'");
        out.push_back(v);
    }
    if (out.size() < 2) throw std::runtime_error(what + ": bad layer shape '" + text + "'");
    return out;
}
// The weights and biases of an MLP of these layer sizes (each at most 65536), as Mlp counts them.
std::uint64_t parameters_of(const std::vector<int>& sizes) {
    std::uint64_t n = 0;
    for (std::size_t l = 0; l + 1 < sizes.size(); ++l)
        n += static_cast<std::uint64_t>(sizes[l] + 1) * static_cast<std::uint64_t>(sizes[l + 1]);
    return n;
}
std::string header_text_of(const std::map<std::string, std::string>& header) {
    std::string h;
    for (const auto& [k, v] : header) h += k + "=" + v + "\n";
    return h;
}
}  // namespace

std::uint64_t fnv1a64(const void* data, std::size_t n, std::uint64_t h) noexcept {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) {
        h ^= p[i];
        h *= 0x100000001b3ULL;
    }
    return h;
}

std::string layers_text(const std::vector<int>& sizes) {
    std::string s;
    for (std::size_t i = 0; i < sizes.size(); ++i) {
        if (i) s.push_back(',');
        s.append(std::to_string(sizes[i]));
    }
    return s;
}

std::string Model::header_text() const {
    return header_text_of(header);
}

std::string serialize(const Model& m) {
    // `layers` always describes the net (callers other than training may not set it): copy
    // the header only, not the weights.
    auto header = m.header;
    header["layers"] = layers_text(m.net.sizes());
    const std::string h = header_text_of(header);
    std::string s(kMagic, sizeof kMagic);
    put(s, kModelFormat);
    put(s, static_cast<std::uint32_t>(h.size()));
    s += h;
    put(s, static_cast<std::uint64_t>(m.net.parameter_count()));
    s.append(reinterpret_cast<const char*>(m.net.theta().data()),
             static_cast<std::size_t>(m.net.parameter_count()) * sizeof(float));
    put(s, fnv1a64(s.data(), s.size()));
    return s;
}

namespace {
// A model whose numbers are not all finite (a diverged training, an edited header) is
// refused: its Q-values are NaN, so every action it ranks would be refused in the run.
void refuse_non_finite(const Model& m, const std::string& what) {
    for (const char* key : {"leak", "load_scale", "reward_scale"}) {
        const auto it = m.header.find(key);
        if (it == m.header.end()) continue;
        const char* text = it->second.c_str();
        char* end = nullptr;
        const double v = std::strtod(text, &end);
        if (end == text || *end != '\0' || !std::isfinite(v))
            throw std::runtime_error(what + ": " + key + " = " + it->second +
                                     " in the header: must be a finite number");
    }
    const auto theta = m.net.theta();
    for (Eigen::Index i = 0; i < theta.size(); ++i)
        if (!std::isfinite(theta[i]))
            throw std::runtime_error(what + ": weight " + std::to_string(i) + " of " +
                                     std::to_string(theta.size()) + " is " +
                                     (std::isnan(theta[i]) ? "nan" : "inf") +
                                     ": not a finite model (a training that diverged?)");
}
}  // namespace

Model deserialize(const std::string& s, const std::string& what) {
    if (s.size() < sizeof kMagic || std::memcmp(s.data(), kMagic, sizeof kMagic) != 0)
        throw std::runtime_error(what + ": not a seqalloc DQN model file (bad magic)");
    if (s.size() < sizeof kMagic + 8 + 8) throw std::runtime_error(what + ": truncated model file");
    // The checksum first: any flipped byte is reported as corruption, not as whatever it hit.
    std::uint64_t stored = 0;
    std::memcpy(&stored, s.data() + s.size() - 8, 8);
    if (fnv1a64(s.data(), s.size() - 8) != stored)
        throw std::runtime_error(what + ": checksum mismatch (corrupt or truncated model file)");
    std::size_t at = sizeof kMagic;
    const auto version = get<std::uint32_t>(s, at, what);
    if (version != kModelFormat)
        throw std::runtime_error(what + ": model format version " + std::to_string(version) +
                                 ", this plugin reads version " + std::to_string(kModelFormat) +
                                 "; retrain it");
    const auto hlen = get<std::uint32_t>(s, at, what);
    if (s.size() - 8 - at < hlen) throw std::runtime_error(what + ": truncated model file");
    Model m;
    std::stringstream hs(s.substr(at, hlen));
    at += hlen;
    std::string line;
    while (std::getline(hs, line)) {
        const auto eq = line.find('=');
        if (eq == std::string::npos)
            throw std::runtime_error(what + ": bad header line '" + line + "'");
        m.header[line.substr(0, eq)] = line.substr(eq + 1);
    }
    for (const char* key : {"layers", "leak", "state", "actions", "k", "load_scale"})
        if (!m.header.count(key)) throw std::runtime_error(what + ": header has no '" + key + "'");
    if (m.header["state"] != kStateDef)
        throw std::runtime_error(what + ": state definition '" + m.header["state"] +
                                 "', this plugin encodes '" + kStateDef + "'");
    const bool value = m.header["actions"] == kValueDef;
    if (m.header["actions"] != kActionDef && !value)
        throw std::runtime_error(what + ": action definition '" + m.header["actions"] +
                                 "', this plugin uses '" + kActionDef + "' (or '" + kValueDef +
                                 "')");
    const std::vector<int> sizes = parse_layers(m.header["layers"], what);
    int k = 0;
    try {
        k = std::stoi(m.header["k"]);
        (void)std::stod(m.header["load_scale"]);
        (void)std::stof(m.header["leak"]);
    } catch (const std::exception&) {
        throw std::runtime_error(what + ": bad k, load_scale or leak in header");
    }
    const int outputs = value ? 1 : 2 * (k + 1);
    if (k < 1 || sizes.front() != 3 * k + 4 || sizes.back() != outputs)
        throw std::runtime_error(what + ": layer shapes " + m.header["layers"] + " do not fit k=" +
                                 std::to_string(k) + " (need " + std::to_string(3 * k + 4) +
                                 " inputs, " + std::to_string(outputs) + " outputs)");
    // The shapes' weight count against the stored count and the bytes there are, before the
    // net is made: a header may claim far more than the file holds.
    const auto n = get<std::uint64_t>(s, at, what);
    const std::uint64_t need = parameters_of(sizes);
    if (n != need)
        throw std::runtime_error(what + ": " + std::to_string(n) +
                                 " parameters, layer shapes need " + std::to_string(need));
    if (n > (s.size() - 8 - at) / sizeof(float) || s.size() - 8 - at != n * sizeof(float))
        throw std::runtime_error(what + ": model file length does not match its header");
    m.net = Mlp(sizes, std::stof(m.header["leak"]));
    std::memcpy(m.net.theta().data(), s.data() + at, n * sizeof(float));
    refuse_non_finite(m, what);
    return m;
}

void save_model(const Model& m, const std::string& path) {
    const std::string bytes = serialize(m);
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot write model file");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw std::runtime_error(path + ": cannot write model file");
}

Model load_model(const std::string& path) {
    const std::string what = "model " + path;
    InputFile in = InputFile::open(path);  // a regular file: a FIFO blocks, a device never ends
    if (!in.ok()) throw std::runtime_error(what + ": cannot open (" + in.problem() + ")");
    std::string bytes;
    const auto more = [&](std::uint64_t n) {
        if (in.read(bytes, n) < 0) throw std::runtime_error(what + ": " + in.problem());
    };
    // The magic first: any other file is refused without reading it. Then the header and the
    // weight count: the file's length must be what they give before the weights are read (a
    // header claiming 10^9 weights, or a hole of 1 GiB after the magic, reads no further).
    more(sizeof kMagic + 8);  // the magic, the format version, the header's length
    if (bytes.size() == sizeof kMagic + 8 &&
        std::memcmp(bytes.data(), kMagic, sizeof kMagic) == 0) {
        std::uint32_t hlen = 0;
        std::memcpy(&hlen, bytes.data() + sizeof kMagic + 4, sizeof hlen);
        const std::uint64_t size = in.size(), head = bytes.size() + hlen + 8;
        std::uint64_t n = 0;
        if (head <= size) {
            more(hlen + 8);
            if (bytes.size() == head) std::memcpy(&n, bytes.data() + head - 8, sizeof n);
        }
        if (bytes.size() != head || n > size / sizeof(float) ||
            head + n * sizeof(float) + 8 != size)
            throw std::runtime_error(what + ": corrupt or truncated model file (" +
                                     std::to_string(size) +
                                     " bytes, not the length its header gives)");
        more(n * sizeof(float) + 8);
    }
    return deserialize(bytes, what);
}

}  // namespace seqalloc::dqn
