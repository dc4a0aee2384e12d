// A bus's construction, configuration checks and the public API that forwards to
// the concern files (see bus_impl.hpp). Nothing here reads a clock.
#include "emulator/bus/bus_impl.hpp"

#include <stdexcept>

#include "protocol/bauds.hpp"
#include "protocol/reply.hpp"

namespace lss::bus {

using namespace detail;

namespace {

std::uint32_t fnv1a(std::string_view s) {
  std::uint32_t h = 2166136261u;
  for (unsigned char c : s) {
    h ^= c;
    h *= 16777619u;
  }
  return h;
}

}  // namespace

std::span<const std::uint32_t> supported_bauds() { return protocol::kSupportedBauds; }

bool is_supported_baud(std::uint32_t baud) { return protocol::is_supported_baud(baud); }

std::uint32_t derive_serial(std::string_view bus_name, std::size_t slot) {
  // 8 digits like real LSS labels: 1xxxx000 + slot; a bus has at most 255 slots.
  return 10'000'000u + (fnv1a(bus_name) % 89'990u) * 1000u + static_cast<std::uint32_t>(slot % 1000);
}

Bus::Impl::Impl(BusConfig cfg, std::unique_ptr<physics::Plant> p, servo::EepromStore& s, TimeUs now_us)
    : config(std::move(cfg)),
      plant(std::move(p)),
      store(s),
      scale(TickScale::of(config.timing)),
      rng(config.seed),
      host_baud(config.baud) {
  validate();
  env.supply_mv = config.supply_mv;
  env.ambient_dc = config.ambient_dc;
  now = ticks(std::max<TimeUs>(now_us, 0));
  built_at = now;
  plant->set_supply_mv(env.supply_mv);
  plant->set_ambient_dc(env.ambient_dc);
  servo::ServoTiming timing{config.boot_delay_us, config.reply_latency_us};
  slots.resize(config.servos.size());
  listeners.resize(slots.size());
  for (std::size_t i = 0; i < slots.size(); ++i) {
    const auto& sc = config.servos[i];
    servo::ServoIdentity identity{sc.model, sc.serial != 0 ? sc.serial : derive_serial(config.name, i),
                                  sc.factory_id, config.baud};
    slots[i].servo.emplace(identity, timing, store);
    slots[i].reply_fn = [this, i](const protocol::Reply& reply, TimeUs ready_us) {
      enqueue_reply(i, reply, ready_us);
    };
  }
  for (std::size_t i = 0; i < slots.size(); ++i) set_power(i, true);
}

void Bus::Impl::validate() {
  if (!plant) throw std::invalid_argument("plant: a bus needs a plant");
  if (!is_supported_baud(config.baud)) throw std::invalid_argument("baud: unsupported " + std::to_string(config.baud));
  if (plant->joint_count() != config.servos.size())
    throw std::invalid_argument("servos: the plant has " + std::to_string(plant->joint_count()) +
                                " joints for " + std::to_string(config.servos.size()) + " servos");
  if (plant->period_us() <= 0) throw std::invalid_argument("plant: period must be positive");
  if (config.reply_latency_us < 0) throw std::invalid_argument("reply_latency_us: must not be negative");
  if (config.boot_delay_us < 0) throw std::invalid_argument("boot_delay_us: must not be negative");
  if (config.servos.size() > 255) throw std::invalid_argument("servos: at most 255 on one bus");
  std::vector<std::uint32_t> serials;
  for (std::size_t i = 0; i < config.servos.size(); ++i) {
    const auto& sc = config.servos[i];
    if (sc.factory_id > 250) throw std::invalid_argument("servos: factory ID " + std::to_string(sc.factory_id) + " (0..250)");
    serials.push_back(sc.serial != 0 ? sc.serial : derive_serial(config.name, i));
  }
  std::sort(serials.begin(), serials.end());
  if (std::adjacent_find(serials.begin(), serials.end()) != serials.end())
    throw std::invalid_argument("servos: two servos share a serial number");
}

Bus::Bus(BusConfig config, std::unique_ptr<physics::Plant> plant, servo::EepromStore& store, TimeUs now_us)
    : impl_(std::make_unique<Impl>(std::move(config), std::move(plant), store, now_us)) {}

Bus::~Bus() = default;

void Bus::host_write(std::span<const std::uint8_t> bytes, TimeUs now_us, std::uint32_t host_baud) {
  advance_to(now_us);
  impl_->host_write(bytes, host_baud);
  impl_->announce({.kind = InputKind::HostWrite, .bytes = bytes, .baud = host_baud});
}

void Bus::advance_to(TimeUs now_us) { impl_->advance_to(now_us); }
TimeUs Bus::next_event_us() const { return impl_->next_event_us(); }
TimeUs Bus::next_output_us() const { return impl_->next_output_us(); }
TimeUs Bus::output_run_end_us(TimeUs from_us, TimeUs within_us) const {
  return impl_->output_run_end_us(from_us, within_us);
}
std::size_t Bus::host_bytes_in_flight() const { return impl_->host_rx.size(); }
bool Bus::wire_idle() const { return impl_->host_rx.empty() && impl_->line.empty(); }
std::int64_t Bus::host_mark() const { return std::max(impl_->now, impl_->host_line_free); }
bool Bus::answered(std::int64_t mark) const {
  const Impl& m = *impl_;
  if (m.now < mark) return false;
  for (const auto& tx : m.line)
    if (tx.source >= 0 && tx.query_end <= mark) return false;
  for (const auto& held : m.slot_held)
    for (const auto& r : held)
      if (r.query_end <= mark) return false;
  return true;
}
void Bus::set_output_sink(OutputSink sink) { impl_->sink = std::move(sink); }
const BusConfig& Bus::config() const { return impl_->config; }
const BusCounters& Bus::counters() const { return impl_->counters; }
std::size_t Bus::servo_count() const { return impl_->slots.size(); }
servo::Servo& Bus::servo(std::size_t slot) {
  servo::Servo& s = *impl_->slots.at(slot).servo;
  impl_->servos_changed();  // the caller may change its timers
  return s;
}
const servo::Servo& Bus::servo(std::size_t slot) const { return *impl_->slots.at(slot).servo; }
physics::Plant& Bus::plant() { return *impl_->plant; }
TimeUs Bus::now_us() const { return impl_->now_us(); }

std::vector<std::size_t> Bus::slots_of_id(std::uint8_t id) const { return impl_->slots_of_id(id); }

void Bus::add_observer(BusObserver* observer) {
  if (observer) impl_->add_observer(observer);
}

void Bus::remove_observer(BusObserver* observer) { impl_->remove_observer(observer); }

}  // namespace lss::bus
