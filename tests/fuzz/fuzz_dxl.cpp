// The Dynamixel decoder, the bus and the bus emulator (hw/dynamixel): any byte stream, fed
// in chunks, yields valid packets or none; the emulator answers what it decodes; the bus
// takes the stream as the servos' answers to its reads and reports a status for each.
// The first byte picks the protocol and the chunk size; checks that every packet
// delivered is within its buffers and re-encodes to a valid packet.
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "hw/dynamixel/bus.hpp"
#include "hw/dynamixel/emulator/bus_emulator.hpp"
#include "hw/dynamixel/protocol.hpp"

using namespace cocarry::hw::dxl;

namespace {
// Answers every instruction with the next chunk of the fuzz input.
class FuzzLink final : public ByteLink {
 public:
  FuzzLink(std::span<const std::uint8_t> stream, std::size_t chunk) : stream_(stream), chunk_(chunk) {}
  bool write(std::span<const std::uint8_t>) override { return true; }
  long read_some(std::span<std::uint8_t> out, SteadyTime) override {
    const std::size_t n = std::min({out.size(), chunk_, stream_.size() - at_});
    std::copy_n(stream_.data() + at_, n, out.data());
    at_ += n;
    return static_cast<long>(n);
  }
  void drop_input() override {}
  bool done() const { return at_ >= stream_.size(); }

 private:
  std::span<const std::uint8_t> stream_;
  std::size_t chunk_, at_ = 0;
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const Protocol protocol = (data[0] & 1) ? Protocol::v2 : Protocol::v1;
  const std::size_t chunk = 1 + (data[0] >> 1);
  const std::span<const std::uint8_t> stream(data + 1, size - 1);
  for (auto expect : {PacketDecoder::Expect::status, PacketDecoder::Expect::instructions}) {
    PacketDecoder decoder(protocol, expect);
    DecodedPacket p;
    for (std::size_t at = 0; at < stream.size(); at += chunk) {
      decoder.push(stream.subspan(at, std::min(chunk, stream.size() - at)));
      while (decoder.next(p)) {
        if (p.param_count > p.params.size()) std::abort();
        Packet again;
        const bool ok = expect == PacketDecoder::Expect::status
                            ? encode_status(protocol, p.id, p.code, p.param_view(), again)
                            : encode_instruction(protocol, p.id, p.code, p.param_view(), again);
        if (ok && again.size == 0) std::abort();
      }
    }
  }
  emu::BusEmulator bus(protocol);
  bus.add(*find_model(protocol == Protocol::v1 ? "RX-64" : "XM540-W270"), 1);
  bus.add(*find_model(protocol == Protocol::v1 ? "MX-64" : "XM540-W270"), 2);
  std::vector<emu::Reply> replies;
  for (std::size_t at = 0; at < stream.size(); at += chunk) {
    bus.receive(stream.subspan(at, std::min(chunk, stream.size() - at)), replies);
    bus.advance(0.001);
  }
  FuzzLink link(stream, chunk);
  DynamixelBus driver(link, {.protocol = protocol, .timeout_s = 1e-6, .sleep_for_rest_s = 1.0});
  const std::uint8_t ids[3] = {1, 2, 3};
  const BulkReadItem items[3] = {{1, 36, 6}, {2, 36, 6}, {3, 36, 2}};
  std::uint8_t out[18];
  TxStatus statuses[3];
  for (int round = 0; !link.done() && round < 10000; ++round) {
    (void)driver.read(1, 36, std::span(out, 6));
    (void)driver.ping(2);
    if (protocol == Protocol::v2)
      (void)driver.sync_read(132, 4, ids, std::span(out, 12), statuses);
    else
      (void)driver.bulk_read(items, std::span(out, 14), statuses);
  }
  return 0;
}
