#include "common/replay/replay_writer.h"

#include <stdexcept>

#include "common/replay/replay_lines.h"

namespace skylane {

namespace {
// `path` when `header` can be recorded; throws before the file is opened (so no file is left
// behind) when the header claims other rules than its world's.
const std::string& Writable(const std::string& path, const ReplayHeader& header) {
  if (header.rules != "skylane" && header.rules != ToString(header.world.rules)) {
    throw std::invalid_argument(path + ": cannot record: the header says rules '" + header.rules +
                                "', its world plays " + ToString(header.world.rules));
  }
  return path;
}
}  // namespace

ReplayWriter::ReplayWriter(const std::string& path, const ReplayHeader& header)
    : path_(Writable(path, header)), out_(path, std::ios::trunc) {
  if (!out_) throw std::runtime_error(path + ": cannot write the replay file");
  if (!header.graph) throw std::invalid_argument("ReplayWriter: header without a graph");
  Write(ReplayHeaderLine(header));
  Check();
}

void ReplayWriter::BeginEpisode(int64_t episode, const Task& task) {
  Write(ReplayEpisodeLine(episode, task));
}

void ReplayWriter::BeginEpisode(int64_t episode, const World& world) {
  Write(ReplayEpisodeLine(episode, world));
}

void ReplayWriter::Step(const World& world, const std::vector<NodeId>& actions,
                        const StepResult& result) {
  Write(ReplayStepLine(world, actions, result));
}

void ReplayWriter::EndEpisode(const World& world, bool aborted) {
  Write(ReplayEndLine(world, aborted));
  ++episodes_;
  Check();
}

void ReplayWriter::Write(const std::string& line) {
  out_ << line << '\n';
  bytes_ += line.size() + 1;
}

void ReplayWriter::Close() {
  out_.close();
  Check();
}

void ReplayWriter::Check() {
  if (!out_.good() && out_.is_open()) throw std::runtime_error(path_ + ": write failed");
}

}  // namespace skylane
