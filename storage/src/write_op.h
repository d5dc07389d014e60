#pragma once

// The operations a WriteBatch carries to the writer thread.

#include <cstddef>
#include <cstdint>
#include <utility>
#include <variant>
#include <vector>

#include "sightline/storage/records.h"
#include "sightline/storage/write_batch.h"

namespace sightline::storage::detail {

struct RemovePose {
  core::AgentId agent = 0;
  core::PoseId id = 0;
};
struct RemoveViewpoint {
  core::AgentId agent = 0;
  ViewpointId id = 0;
};
struct RemoveTopoNode {
  core::AgentId agent = 0;
  core::TopoNodeId id = 0;
};
struct RemoveTopoEdge {
  TopoEdgeKey key;
};
struct RemoveFrontier {
  core::AgentId owner = 0;
  std::uint64_t uid = 0;
  double stamp_s = 0.0;
};

using BulkOp = std::variant<AgentRecord, PoseRecord, RemovePose, ViewpointRecord, RemoveViewpoint,
                            TopoNodeRecord, RemoveTopoNode, TopoEdgeRecord, RemoveTopoEdge,
                            core::FrontierSummary, RemoveFrontier, EventRecord>;

struct WriteOp {
  BulkOp op;
  std::size_t bytes = 0;  // approximate memory held, for the queue's byte bound
};

/// The store's access to a batch's operations.
struct WriteBatchAccess {
  static std::vector<WriteOp> take(WriteBatch& batch) {
    batch.bytes_ = 0;
    return std::exchange(batch.ops_, {});
  }
};

}  // namespace sightline::storage::detail
