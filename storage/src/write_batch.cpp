#include "sightline/storage/write_batch.h"

#include <utility>

#include "validation.h"
#include "write_op.h"

namespace sightline::storage {

using detail::WriteOp;

WriteBatch::WriteBatch() = default;
WriteBatch::~WriteBatch() = default;
WriteBatch::WriteBatch(WriteBatch&&) noexcept = default;
WriteBatch& WriteBatch::operator=(WriteBatch&&) noexcept = default;

std::size_t WriteBatch::size() const { return ops_.size(); }
bool WriteBatch::empty() const { return ops_.empty(); }

void WriteBatch::clear() {
  ops_.clear();
  bytes_ = 0;
}

Status WriteBatch::add(WriteOp op) {
  op.bytes += sizeof(WriteOp);
  bytes_ += op.bytes;
  ops_.push_back(std::move(op));
  return Ok{};
}

Status WriteBatch::upsert_agent(AgentRecord agent) {
  if (auto s = validation::check(agent); !s) return s;
  const std::size_t extra = agent.name.size() + agent.status_json.size();
  return add(WriteOp{std::move(agent), extra});
}

Status WriteBatch::upsert_pose(PoseRecord pose) {
  if (auto s = validation::check(pose); !s) return s;
  return add(WriteOp{pose, 0});
}

Status WriteBatch::remove_pose(core::AgentId agent, core::PoseId id) {
  if (auto s = validation::check_id(id, "pose.id"); !s) return s;
  return add(WriteOp{detail::RemovePose{agent, id}, 0});
}

Status WriteBatch::upsert_viewpoint(ViewpointRecord viewpoint) {
  if (auto s = validation::check(viewpoint); !s) return s;
  const std::size_t extra = viewpoint.vertices.size() * sizeof(viewpoint.vertices[0]) +
                            viewpoint.triangles.size() * sizeof(viewpoint.triangles[0]);
  return add(WriteOp{std::move(viewpoint), extra});
}

Status WriteBatch::remove_viewpoint(core::AgentId agent, ViewpointId id) {
  if (auto s = validation::check_id(id, "viewpoint.id"); !s) return s;
  return add(WriteOp{detail::RemoveViewpoint{agent, id}, 0});
}

Status WriteBatch::upsert_topo_node(TopoNodeRecord node) {
  if (auto s = validation::check(node); !s) return s;
  return add(WriteOp{node, 0});
}

Status WriteBatch::remove_topo_node(core::AgentId agent, core::TopoNodeId id) {
  return add(WriteOp{detail::RemoveTopoNode{agent, id}, 0});
}

Status WriteBatch::upsert_topo_edge(TopoEdgeRecord edge) {
  if (auto s = validation::check(edge); !s) return s;
  return add(WriteOp{edge, 0});
}

Status WriteBatch::remove_topo_edge(const TopoEdgeKey& key) {
  return add(WriteOp{detail::RemoveTopoEdge{key}, 0});
}

Status WriteBatch::upsert_frontier(const core::FrontierSummary& frontier) {
  if (auto s = validation::check(frontier); !s) return s;
  return add(WriteOp{frontier, 0});
}

Status WriteBatch::remove_frontier(core::AgentId owner, std::uint64_t uid, double stamp_s) {
  if (auto s = validation::check_id(uid, "frontier.uid"); !s) return s;
  if (auto s = validation::check_finite(stamp_s, "frontier removal stamp_s"); !s) return s;
  return add(WriteOp{detail::RemoveFrontier{owner, uid, stamp_s}, 0});
}

Status WriteBatch::append_event(EventRecord event) {
  if (auto s = validation::check(event); !s) return s;
  const std::size_t extra = event.source.size() + event.message.size() +
                            (event.detail_json ? event.detail_json->size() : 0);
  return add(WriteOp{std::move(event), extra});
}

}  // namespace sightline::storage
