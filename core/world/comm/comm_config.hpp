// core/world/comm/comm_config.hpp — every parameter of the communication models, with its default.
//
// One plain struct, filled from scenario keys (`comm = chain`, `loss_rate = 0.1`, ...), so
// the kernel, the CLI and the result store see the same names. The defaults make `comm`
// alone change nothing but the schedule (no loss, zero delay, no airtime); each cost is
// opted into by its key. docs/protocols.md documents every key.
//
//   seqalloc::comm::CommConfig cfg;
//   set_key(cfg, "loss_model", "gilbert");   // returns false for a key that is not ours
//   set_key(cfg, "loss_rate", "0.1");
//   validate(cfg);                           // throws ConfigError naming the key and range
#pragma once
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/base/key_table.hpp"
#include "seqalloc/types.hpp"

namespace seqalloc::comm {

// Bad user input (one line naming the key and its allowed values): the CLI exits with 2.
using ConfigError = InputError;

enum class CommMode : std::uint8_t { ideal = 0, chain = 1, aloha = 2 };
enum class LossModel : std::uint8_t { none = 0, bernoulli = 1, gilbert = 2 };
enum class DelayDist : std::uint8_t { constant = 0, exponential = 1, uniform = 2 };

struct CommConfig {
    CommMode mode = CommMode::ideal;  // comm: ideal = information arrives instantly
    // Link loss (per transmission, i.e. per try on one hop).
    LossModel loss_model = LossModel::none;  // loss_model
    double loss_rate = 0.0;                  // loss_rate: mean loss probability, [0, 1)
    double burst_length = 4.0;  // burst_length: gilbert, mean bad-state run (transmissions), ≥ 1
    double bad_loss = 1.0;      // gilbert_bad_loss: loss probability in the bad state
    double good_loss = 0.0;     // gilbert_good_loss: loss probability in the good state
    // Per-hop delay = random propagation/processing delay + airtime.
    double hop_delay = 0.0;                         // hop_delay: mean, in time steps
    DelayDist delay_dist = DelayDist::exponential;  // delay_dist
    double bitrate = 0.0;                           // bitrate: bit/s; 0 = airtime not modelled
    double step_seconds = 1.0;  // step_seconds: wall-clock length of one time step
    // Retransmission (stop-and-wait on each hop).
    int max_tries = 4;      // max_tries: transmissions per hop before giving up
    double timeout = 0.05;  // timeout: time steps between tries on one hop
    // Message sizes.
    int header_bytes = 8;  // header_bytes: per message
    int state_bytes = 16;  // state_bytes: one robot's local state (position, task status)
    int action_bytes = 2;  // action_bytes: one action (η1, η2)
    // Slotted ALOHA (comm = aloha).
    double slot_time = 0.0;  // slot_time: time steps per slot; 0 = free (ideal timing)
    int beacon_frames = 6;   // beacon_frames: frames of the beacon phase
    int beacon_slots = 16;   // beacon_slots: slots per beacon frame
    int max_slots = 100000;  // aloha_max_slots: cap on the data slots of one exchange
};

const char* to_string(CommMode m) noexcept;
const char* to_string(LossModel m) noexcept;
const char* to_string(DelayDist d) noexcept;

// The key table (core/base/key_table.hpp): one row per key, in the order of params().
keys::Table<CommConfig> comm_keys() noexcept;

// Set one key from text. Returns false when `key` is not a comm key (so the caller can
// try its own); throws ConfigError on a bad value.
bool set_key(CommConfig& cfg, std::string_view key, std::string_view value);

// Every key with its current value as text, in a fixed order (for run_param storage and
// scenario hashing), and a one-line help per key with its default (for the CLI).
std::vector<std::pair<std::string, std::string>> params(const CommConfig& cfg);
std::vector<std::pair<std::string, std::string>> key_help();

// Every row's range, then the checks across keys: gilbert_good_loss < gilbert_bad_loss,
// bitrate 0 or >= 1, and the Gilbert–Elliott feasibility condition (docs/protocols.md).
void validate(const CommConfig& cfg);

// Time-step quantities converted to ticks (rounded to nearest).
Tick steps_to_ticks(double steps) noexcept;

}  // namespace seqalloc::comm
