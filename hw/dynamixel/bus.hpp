#pragma once
// One Dynamixel bus: instruction out, status back, on a half-duplex byte link. Every
// transaction that expects a status packet waits at most BusParams::timeout_s for it and
// sends the instruction once more on a timeout, a corrupt answer or a transmission error
// the servo reports (checksum / CRC bit); what happened is counted in BusStats. Nothing
// allocates after construction, so the control loop may call it.

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hw/dynamixel/byte_link.hpp"
#include "hw/dynamixel/protocol.hpp"

namespace cocarry::hw::dxl {

struct BusParams {
  Protocol protocol = Protocol::v1;
  unsigned baud = 1'000'000;  // the link's rate, for the wire-time figures [bit/s]
  // Longest wait for a status packet after the instruction has been written [s]: the
  // answer's own wire time, the servo's return delay (up to 508 us) and a USB adapter's
  // latency timer (1 ms once lowered) fit many times; what is left is for a loaded
  // machine's scheduling delays. A silent servo costs two of them, after which its device
  // reports an error and the loop stops safely.
  double timeout_s = 0.008;
  int retries = 1;  // further attempts after a failed one
  // Once part of the answers is in and the rest takes at least this long on the wire,
  // sleep through it before reading again [s]: fewer wake-ups (CPU) for the sleep's
  // overshoot (the kernel's 50 us timer slack), which a long rest hides; 1 = never.
  double sleep_for_rest_s = 200e-6;
  // 2: every instruction to one id is answered (factory default); 1: only READ and PING.
  int status_return_level = 2;
};

enum class TxResult : std::uint8_t {
  ok,
  servo_error,  // a status packet whose error byte reports a command or hardware error
  timeout,      // no status packet from that id
  corrupt,      // bytes arrived, but no valid status packet of the expected size
  io_error,     // the link failed
  bad_request,  // the instruction could not be built (sizes, ids)
};
const char* to_string(TxResult result);

struct TxStatus {
  TxResult result = TxResult::ok;
  std::uint8_t error = 0;  // the servo's error byte (servo_error, or a warning bit with ok)
  bool ok() const { return result == TxResult::ok; }
};

struct BusStats {
  std::uint64_t instructions = 0;    // instruction packets written (retries included)
  std::uint64_t status_packets = 0;  // valid status packets taken
  std::uint64_t retries = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t corrupt = 0;       // corrupt or wrong-sized answers
  std::uint64_t stray = 0;         // valid status packets from another id (late answers)
  std::uint64_t servo_errors = 0;  // status packets with an error byte set
  std::uint64_t io_errors = 0;
  std::uint64_t bytes_written = 0, bytes_read = 0;
  std::uint64_t link_reads = 0;  // read_some() calls that returned bytes (wake-ups)
  // Time the bytes take on the wire at the bus's baud rate (10 bits a byte) [s].
  double wire_time_s(unsigned baud) const {
    return 10.0 * static_cast<double>(bytes_written + bytes_read) / baud;
  }
};

struct BulkReadItem {
  std::uint8_t id = 0;
  std::uint8_t address = 0;
  std::uint8_t size = 0;
};

// Largest number of servos one sync or bulk read asks.
inline constexpr std::size_t kMaxReadSlots = 32;

class DynamixelBus {
 public:
  // The link must outlive the bus. Throws std::invalid_argument for invalid params.
  DynamixelBus(ByteLink& link, const BusParams& params);

  Protocol protocol() const { return params_.protocol; }
  const BusParams& params() const { return params_; }
  const BusStats& stats() const { return stats_; }

  // PING; the 2.0 answer carries the model number (1.0: read it from the control table).
  [[nodiscard]] TxStatus ping(std::uint8_t id, std::uint16_t* model_number = nullptr);
  // READ of out.size() bytes at `address`.
  [[nodiscard]] TxStatus read(std::uint8_t id, std::uint16_t address, std::span<std::uint8_t> out);
  // WRITE; waits for the status packet when the status return level says one comes.
  [[nodiscard]] TxStatus write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data);
  // SYNC_WRITE of `size` bytes at `address` to each id; data holds them in the order of
  // ids. Broadcast: nobody answers, so only an I/O error can be seen.
  [[nodiscard]] TxStatus sync_write(std::uint16_t address, std::uint16_t size,
                                    std::span<const std::uint8_t> ids, std::span<const std::uint8_t> data);
  // 2.0 SYNC_READ of `size` bytes at `address` from each id: out holds them in the order of
  // ids, statuses one per id. A servo whose answer is missing or corrupt is asked again
  // with READ (the retry). Returns the number of ids answered.
  int sync_read(std::uint16_t address, std::uint16_t size, std::span<const std::uint8_t> ids,
                std::span<std::uint8_t> out, std::span<TxStatus> statuses);
  // 1.0 BULK_READ (MX series; the servos answer in the order of items): out holds each
  // item's bytes one after the other, statuses one per item; retries as sync_read.
  int bulk_read(std::span<const BulkReadItem> items, std::span<std::uint8_t> out,
                std::span<TxStatus> statuses);

 private:
  // Sends the instruction; with `answer`, waits for id's status packet with out.size()
  // parameter bytes into out, and sends it again up to `retries` times.
  TxStatus transact(std::uint8_t id, std::uint8_t instruction, std::span<const std::uint8_t> params,
                    std::span<std::uint8_t> out, bool answer, int retries);
  TxStatus read(std::uint8_t id, std::uint16_t address, std::span<std::uint8_t> out, int retries);
  bool send(const Packet& packet);
  void start_transaction();
  // One status packet expected: from `id`, with out.size() parameters, into out.
  struct Slot {
    std::uint8_t id = 0;
    std::span<std::uint8_t> out;
    TxStatus status;
    bool pending = true;
  };
  // Takes status packets for the slots until each has answered, all the bytes their
  // answers take have arrived, or the timeout (plus the answers' wire time) has passed.
  // Answers may come in any order; one from an id no slot waits for is counted as stray.
  void collect(std::span<Slot> slots);
  // Sends a broadcast read instruction and collects the answers for slots_[0 .. n).
  int read_many(std::uint8_t instruction, std::span<const std::uint8_t> params, std::span<TxStatus> statuses);
  // Asks each slot that failed for a reason a repetition may cure once more with READ.
  int retry_failed(std::span<Slot> slots, std::span<const std::uint16_t> addresses,
                   std::span<TxStatus> statuses);
  std::size_t status_packet_bytes(std::size_t params) const;

  ByteLink& link_;
  BusParams params_;
  std::chrono::nanoseconds timeout_;
  PacketDecoder decoder_;
  Packet packet_;
  DecodedPacket received_;
  std::array<std::uint8_t, kMaxParams> params_buffer_{};
  std::array<std::uint8_t, 256> read_buffer_{};
  std::array<Slot, kMaxReadSlots> slots_{};
  std::array<std::uint16_t, kMaxReadSlots> slot_addresses_{};
  BusStats stats_;
  bool line_dirty_ = true;  // unknown bytes may wait in the link (at first, or after a failure)
};

}  // namespace cocarry::hw::dxl
