// Incremental LSS frame parser. One state machine over bytes; every field is
// fixed-size, nothing allocates, nothing throws. The accepted grammar and each
// deliberate choice (spaces, words, decimals, overflow, group lines, longest
// match) are written down in docs/protocol-notes.md "Framing and parsing".
#include "protocol/parser.hpp"

#include <limits>
#include <string_view>

namespace lss::protocol {
namespace {

constexpr bool is_letter(char c) { return c >= 'A' && c <= 'Z'; }
constexpr bool is_digit(char c) { return c >= '0' && c <= '9'; }
constexpr bool is_sign(char c) { return c == '-' || c == '+'; }
constexpr std::uint32_t kMagnitudeLimit = 2147483648u;  // |INT32_MIN|

}  // namespace

bool Parser::accumulate(Number& n, char c) {
  if (is_sign(c)) {
    if (n.have_sign || n.have_digits || n.word) return false;
    n.have_sign = true;
    n.negative = c == '-';
    return true;
  }
  if (n.word) return false;
  n.have_digits = true;
  if (!n.overflow) {
    const std::uint64_t m = std::uint64_t{n.magnitude} * 10u + static_cast<std::uint64_t>(c - '0');
    if (m > kMagnitudeLimit) {
      n.overflow = true;  // sticky: the digits keep coming, nothing grows
    } else {
      n.magnitude = static_cast<std::uint32_t>(m);
    }
  }
  return true;
}

namespace {
/// The int32 value of a complete number, or nullopt if it does not fit.
template <class N>
std::optional<std::int32_t> to_int32(const N& n) {
  if (n.overflow) return std::nullopt;
  if (n.negative) {
    if (n.magnitude > kMagnitudeLimit) return std::nullopt;
    return static_cast<std::int32_t>(-static_cast<std::int64_t>(n.magnitude));
  }
  if (n.magnitude > static_cast<std::uint32_t>(std::numeric_limits<std::int32_t>::max())) return std::nullopt;
  return static_cast<std::int32_t>(n.magnitude);
}
}  // namespace

void Parser::reset() {
  const ParserStats keep = stats_;
  *this = Parser{};
  stats_ = keep;
}

void Parser::start_frame() {
  state_ = State::Id;
  len_ = 1;
  id_ = 0;
  have_id_ = false;
  start_group_command();
  len_ = 1;
  state_ = State::Id;
}

void Parser::start_group_command() {
  spec_ = nullptr;
  value_ = {};
  mod_ = nullptr;
  mod_value_ = {};
  mod_count_ = 0;
  mod_invalid_ = false;
  len_ = run_len_;
  state_ = State::Letters;
}

void Parser::count_discarded() {
  ++stats_.discarded_frames;
  stats_.garbage_bytes += len_;
}

void Parser::discard() {
  count_discarded();
  state_ = State::Discard;
}

bool Parser::append_letter(char c) {
  if (run_len_ >= kMaxLetters) return false;
  run_[run_len_++] = c;
  run_key_ = key_append(run_key_, c);
  return true;
}

bool Parser::run_can_be_modifier() const {
  if (spec_ == nullptr || spec_->modifiers == 0) return false;
  const std::string_view run(run_, run_len_);
  for (const ModifierSpec& m : modifier_table())
    if ((spec_->modifiers & mod_bit(m.mod)) != 0 && m.letters.starts_with(run)) return true;
  return false;
}

const ModifierSpec* Parser::run_exact_modifier() const {
  if (spec_ == nullptr || spec_->modifiers == 0) return nullptr;
  const std::string_view run(run_, run_len_);
  for (const ModifierSpec& m : modifier_table())
    if ((spec_->modifiers & mod_bit(m.mod)) != 0 && m.letters == run) return &m;
  return nullptr;
}

void Parser::store_modifier() {
  const ModifierSpec* m = mod_;
  mod_ = nullptr;
  if (m == nullptr) return;
  const Number n = mod_value_;
  mod_value_ = {};
  if (!n.have_digits) {
    // `#5D100T\r`: a modifier without a value is ignored; a bare sign is malformed.
    if (n.have_sign) mod_invalid_ = true;
    return;
  }
  const auto v = to_int32(n);
  if (!v || *v < m->min || *v > m->max) {
    mod_invalid_ = true;
    return;
  }
  for (std::uint8_t i = 0; i < mod_count_; ++i) {
    if (mods_[i].mod == m->mod) {  // repeated modifier: the last one wins
      mods_[i].value = *v;
      return;
    }
  }
  if (mod_count_ < kMaxModifiers) mods_[mod_count_++] = Modifier{m->mod, *v};
}

bool Parser::resolve_run_as_command() {
  spec_ = find_command_key(run_key_);
  if (spec_ != nullptr) return true;
  // `EMTrue` / `EMFalse` (the Python library sends str(True)): the longest row
  // that is a prefix of the run, followed by exactly the word TRUE or FALSE.
  const std::string_view run(run_, run_len_);
  for (std::size_t n = run.size() - 1; n > 0; --n) {
    const CommandSpec* s = find_command_key(letters_key(run.substr(0, n)));
    if (s == nullptr) continue;
    const std::string_view rest = run.substr(n);
    if (!accepts_word_value(*s) || (rest != "TRUE" && rest != "FALSE")) return false;
    spec_ = s;
    value_ = {};
    value_.have_digits = true;
    value_.word = true;
    value_.magnitude = rest == "TRUE" ? 1u : 0u;
    return true;
  }
  return false;
}

std::optional<Frame> Parser::complete_command() {
  if (spec_ == nullptr || mod_invalid_) {
    count_discarded();
    return std::nullopt;
  }
  Frame f;
  f.id = static_cast<std::uint8_t>(id_);
  f.spec = spec_;
  if (value_.have_sign && !value_.have_digits) {  // `#5D-\r`
    count_discarded();
    return std::nullopt;
  }
  if (value_.have_digits) {
    const auto v = to_int32(value_);
    if (!v) {  // beyond 32 bits: malformed, whatever the row
      count_discarded();
      return std::nullopt;
    }
    if (spec_->value_use != ValueUse::None) {
      std::int32_t x = *v;
      if (x < spec_->min || x > spec_->max) {
        if (spec_->range_rule == RangeRule::Ignore) {
          count_discarded();
          return std::nullopt;
        }
        x = x < spec_->min ? spec_->min : spec_->max;
      }
      f.value = x;
    }  // else: a value on a command that takes none is ignored (`#5L1`)
  } else if (spec_->value_use == ValueUse::Required) {
    count_discarded();
    return std::nullopt;
  }
  f.modifiers = mods_;
  f.modifier_count = mod_count_;
  ++stats_.frames;
  return f;
}

std::optional<Frame> Parser::finish() {
  switch (state_) {
    case State::Idle:
    case State::Discard:
      return std::nullopt;
    case State::Id:  // `#\r`, `#5\r`: no command
      count_discarded();
      return std::nullopt;
    case State::Letters:
      if (!resolve_run_as_command()) {
        count_discarded();
        return std::nullopt;
      }
      return complete_command();
    case State::Value:
      return complete_command();
    case State::ModLetters: {
      // The run is still a prefix of an accepted modifier ("C", "S", "T", "SD" ...).
      // An exact modifier without a value is ignored (`#5D100T\r`); anything else
      // (`#5D100C\r`) is dropped. No row of the table is such a prefix, so no
      // real command is lost here; check_table() guards that.
      if (run_exact_modifier() != nullptr) return complete_command();
      // Not a modifier: the frame before the run is completed (or discarded,
      // counting its own bytes), and the run's bytes are dropped on their own.
      len_ = static_cast<std::uint8_t>(len_ - run_len_);
      auto f = complete_command();
      ++stats_.discarded_frames;
      stats_.garbage_bytes += run_len_;
      return f;
    }
    case State::ModValue:
      store_modifier();
      return complete_command();
  }
  return std::nullopt;
}

std::optional<Frame> Parser::push(std::uint8_t byte) {
  char c = static_cast<char>(byte);
  if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');

  if (c == '#') {
    auto f = finish();
    start_frame();
    return f;
  }
  if (c == '\r' || c == '\n') {
    auto f = finish();
    state_ = State::Idle;
    return f;
  }
  if (state_ == State::Idle || state_ == State::Discard) {
    ++stats_.garbage_bytes;
    return std::nullopt;
  }
  if (++len_ > kMaxFrameLength) {
    discard();
    return std::nullopt;
  }
  if (c == ' ' || c == '\t') return std::nullopt;  // spaces are ignored inside a frame

  switch (state_) {
    case State::Id: return on_id(c);
    case State::Letters: return on_letters(c);
    case State::Value:
    case State::ModValue: return on_value(c);
    case State::ModLetters: return on_mod_letters(c);
    case State::Idle:
    case State::Discard: break;
  }
  return std::nullopt;
}

std::optional<Frame> Parser::on_id(char c) {
  if (is_digit(c)) {
    id_ = static_cast<std::uint16_t>(id_ * 10u + static_cast<unsigned>(c - '0'));
    if (id_ > 999) id_ = 999;
    have_id_ = true;
  } else if (is_letter(c) && have_id_ && id_ <= kMode255Id) {
    run_len_ = 0;
    run_key_ = 0;
    append_letter(c);
    state_ = State::Letters;
  } else {
    discard();
  }
  return std::nullopt;
}

std::optional<Frame> Parser::on_letters(char c) {
  if (is_letter(c)) {
    if (!append_letter(c)) discard();
  } else if ((is_digit(c) || is_sign(c)) && resolve_run_as_command()) {
    state_ = State::Value;
    if (!accumulate(value_, c)) discard();
  } else {
    discard();  // '.', '*', control bytes, unknown letters before a value
  }
  return std::nullopt;
}

std::optional<Frame> Parser::on_value(char c) {
  if (is_digit(c) || is_sign(c)) {
    if (!accumulate(state_ == State::Value ? value_ : mod_value_, c)) discard();
    return std::nullopt;
  }
  if (!is_letter(c)) {
    discard();
    return std::nullopt;
  }
  if (state_ == State::Value && value_.have_sign && !value_.have_digits) {
    discard();
    return std::nullopt;
  }
  if (state_ == State::ModValue) store_modifier();
  run_len_ = 0;
  run_key_ = 0;
  append_letter(c);
  if (run_can_be_modifier()) {
    state_ = State::ModLetters;
    return std::nullopt;
  }
  len_ = static_cast<std::uint8_t>(len_ - run_len_);  // the run is the next command's
  auto f = complete_command();
  start_group_command();
  return f;
}

std::optional<Frame> Parser::on_mod_letters(char c) {
  if (is_letter(c)) {
    if (!append_letter(c)) {
      discard();
      return std::nullopt;
    }
    if (run_can_be_modifier()) return std::nullopt;
    len_ = static_cast<std::uint8_t>(len_ - run_len_);  // the run is the next command's
    auto f = complete_command();  // not a modifier: a new command of the group line
    start_group_command();
    return f;
  }
  if (!is_digit(c) && !is_sign(c)) {
    discard();
    return std::nullopt;
  }
  if (const ModifierSpec* m = run_exact_modifier()) {
    mod_ = m;
    mod_value_ = {};
    state_ = State::ModValue;
    if (!accumulate(mod_value_, c)) discard();
    return std::nullopt;
  }
  len_ = static_cast<std::uint8_t>(len_ - run_len_ - 1);  // the run and this byte are the next command's
  auto f = complete_command();  // `#5D100C5`: "C" is a command of its own
  start_group_command();
  ++len_;
  if (resolve_run_as_command()) {
    state_ = State::Value;
    if (!accumulate(value_, c)) discard();
  } else {
    discard();
  }
  return f;
}

}  // namespace lss::protocol
