#pragma once

// A group of bulk writes that MissionStore::write() commits in one
// transaction, all or nothing. Records are validated as they are added (finite
// numbers, ids, sizes, UTF-8 text, valid JSON), so a batch that reaches the
// store holds only records the database accepts; an invalid record is not
// added and the rest of the batch is kept.
//
// Not thread-safe (an ordinary value); build it on one thread and hand it to
// the store.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "sightline/storage/records.h"
#include "sightline/storage/result.h"

namespace sightline::storage {

namespace detail {
struct WriteOp;
struct WriteBatchAccess;
}  // namespace detail

class WriteBatch {
 public:
  WriteBatch();
  ~WriteBatch();
  WriteBatch(WriteBatch&&) noexcept;
  WriteBatch& operator=(WriteBatch&&) noexcept;
  WriteBatch(const WriteBatch&) = delete;
  WriteBatch& operator=(const WriteBatch&) = delete;

  /// Inserts or replaces the agent's row.
  Status upsert_agent(AgentRecord agent);

  /// Inserts a pose or replaces it (a correction).
  Status upsert_pose(PoseRecord pose);
  /// Deletes a pose; absent poses are ignored.
  Status remove_pose(core::AgentId agent, core::PoseId id);

  Status upsert_viewpoint(ViewpointRecord viewpoint);
  Status remove_viewpoint(core::AgentId agent, ViewpointId id);

  Status upsert_topo_node(TopoNodeRecord node);
  /// Deletes a node; edges are keyed on their own and are not touched.
  Status remove_topo_node(core::AgentId agent, core::TopoNodeId id);
  Status upsert_topo_edge(TopoEdgeRecord edge);
  Status remove_topo_edge(const TopoEdgeKey& key);

  /// Sets a frontier's current state and appends the version to its history,
  /// when the version is newer than the stored one (or the frontier is new).
  /// The same version again (a resend after a link outage) or an older one (a
  /// late sample) changes nothing; a removed frontier comes back with a newer
  /// version.
  Status upsert_frontier(const core::FrontierSummary& frontier);
  /// Marks a frontier removed at `stamp_s` (its owner disposed it) and
  /// appends that to its history; removing an absent or removed frontier is a
  /// no-op.
  Status remove_frontier(core::AgentId owner, std::uint64_t uid, double stamp_s);

  /// Appends to the event log (the id is assigned at commit).
  Status append_event(EventRecord event);

  std::size_t size() const;
  bool empty() const;
  /// Approximate memory held by the records, bytes (the queue's byte bound).
  std::size_t bytes() const { return bytes_; }
  void clear();

 private:
  friend struct detail::WriteBatchAccess;
  Status add(detail::WriteOp op);

  std::vector<detail::WriteOp> ops_;
  std::size_t bytes_ = 0;
};

}  // namespace sightline::storage
