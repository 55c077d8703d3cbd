#include "model.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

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
    for (std::size_t i = 0; i < theta.size(); ++i)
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
    m.net = Mlp(sizes, std::stof(m.header["leak"]));
    const auto n = get<std::uint64_t>(s, at, what);
    if (n != static_cast<std::uint64_t>(m.net.parameter_count()))
        throw std::runtime_error(what + ": " + std::to_string(n) +
                                 " parameters, layer shapes need " +
                                 std::to_string(m.net.parameter_count()));
    if (s.size() - 8 - at != n * sizeof(float))
        throw std::runtime_error(what + ": model file length does not match its header");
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
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("model " + path + ": cannot open");
    // The magic first: any other file is refused without reading it all, and a device such
    // as /dev/zero would never end.
    std::string bytes(sizeof kMagic, '\0');
    in.read(bytes.data(), sizeof kMagic);
    bytes.resize(static_cast<std::size_t>(in.gcount()));
    if (bytes.size() == sizeof kMagic && std::memcmp(bytes.data(), kMagic, sizeof kMagic) == 0) {
        std::ostringstream ss;
        ss << in.rdbuf();
        bytes += ss.str();
    }
    return deserialize(bytes, "model " + path);
}

}  // namespace seqalloc::dqn
