// What a room knows of a member: an id, a label for logs, and a way to send it messages.
#pragma once

#include <cstdint>
#include <string>

#include "proto/messages.h"
#include "server/lockstep.h"
#include "skylane.pb.h"

namespace skylane::server {

class Participant {
 public:
  virtual ~Participant() = default;
  virtual ParticipantId participant_id() const = 0;
  virtual const std::string& name() const = 0;  // the Hello name (a valid UTF-8 string)
  virtual std::string label() const = 0;        // "#id name@peer"
  virtual wire::Role role() const = 0;
  // The protocol minor its Hello announced (swarm observations need 4).
  virtual uint32_t protocol_minor() const { return 0; }
  // Queues a message for this member; never blocks.
  virtual void Send(const wire::Envelope& message) = 0;
  // Queues a frame serialized once for several members.
  virtual void SendFrame(const wire::Frame& frame) = 0;
  virtual void SendError(wire::ErrorCode code, const std::string& message, bool fatal = false) = 0;
  // Flushes what is queued and closes the connection (`reason` goes to the log).
  virtual void Disconnect(const std::string& reason) = 0;
};

}  // namespace skylane::server
