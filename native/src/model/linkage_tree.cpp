#include "popup/linkage_tree.h"

#include <string>

#include "popup/error.h"

namespace popup {

const char* to_string(NodeType type) {
  switch (type) {
    case NodeType::PM: return "PM";
    case NodeType::VM: return "VM";
    case NodeType::SM: return "SM";
    case NodeType::EP: return "EP";
  }
  return "?";
}

const char* to_string(LinkageKind kind) {
  switch (kind) {
    case LinkageKind::Root: return "root";
    case LinkageKind::Opposite: return "opposite";
    case LinkageKind::Inner: return "inner";
    case LinkageKind::Supplemental: return "supplemental";
    case LinkageKind::Slide: return "slide";
    case LinkageKind::Extended: return "extended";
  }
  return "?";
}

NodeType node_type_from_string(const std::string& name) {
  for (NodeType t : {NodeType::PM, NodeType::VM, NodeType::SM, NodeType::EP})
    if (name == to_string(t)) return t;
  throw Error("unknown node type '" + name + "' (expected PM, VM, SM or EP)");
}

LinkageKind linkage_kind_from_string(const std::string& name) {
  for (LinkageKind k : {LinkageKind::Root, LinkageKind::Opposite, LinkageKind::Inner, LinkageKind::Supplemental,
                        LinkageKind::Slide, LinkageKind::Extended})
    if (name == to_string(k)) return k;
  throw Error("unknown linkage kind '" + name +
              "' (expected root, opposite, inner, supplemental, slide or extended)");
}

int LinkageTree::parameter_count(const LinkageNode& node) {
  const bool root = node.linkage == LinkageKind::Root;
  switch (node.type) {
    case NodeType::PM: return root ? 12 : 10;
    case NodeType::VM: return root ? 13 : 11;
    case NodeType::SM: return 5;
    case NodeType::EP: {
      const int n = static_cast<int>(node.parameters.size());
      return (n >= 6 && n <= 12 && n % 2 == 0) ? n : 12;
    }
  }
  return 0;
}

int LinkageTree::parameter_count() const {
  int total = 0;
  for (const LinkageNode& node : nodes) total += parameter_count(node);
  return total;
}

Eigen::VectorXd LinkageTree::encode() const {
  Eigen::VectorXd x(static_cast<Eigen::Index>(parameter_count()));
  Eigen::Index k = 0;
  for (const LinkageNode& node : nodes)
    for (double value : node.parameters) x[k++] = value;
  return x;
}

void LinkageTree::decode(const Eigen::VectorXd& x) {
  if (x.size() != parameter_count())
    throw Error("parameter vector has " + std::to_string(x.size()) + " values; this linkage tree needs " +
                std::to_string(parameter_count()));
  Eigen::Index k = 0;
  for (LinkageNode& node : nodes) {
    const int n = parameter_count(node);
    node.parameters.assign(x.data() + k, x.data() + k + n);
    k += n;
  }
}

void LinkageTree::validate_structure() const {
  if (nodes.empty()) throw Error("linkage tree is empty: it needs a root PM or VM");
  for (size_t i = 0; i < nodes.size(); ++i) {
    const LinkageNode& node = nodes[i];
    const std::string where = "linkage tree node " + std::to_string(i) + " (" + to_string(node.type) + ")";
    if (i == 0) {
      if (!node.is_mechanism() || node.linkage != LinkageKind::Root || node.parent != -1)
        throw Error(where + ": the first node must be the root, a PM or VM with linkage 'root' and no parent");
    } else {
      if (node.linkage == LinkageKind::Root || node.parent < 0)
        throw Error(where + ": only the first node may be the root");
      if (node.parent >= static_cast<int>(i))
        throw Error(where + ": its parent " + std::to_string(node.parent) + " must come before it");
      const LinkageNode& parent = nodes[node.parent];
      if (!parent.is_mechanism())
        throw Error(where + ": its parent is an " + to_string(parent.type) + ", which can only be a leaf");
      const bool hinge = node.is_hinge_linked();
      if (node.is_mechanism() != hinge)
        throw Error(where + ": a PM or VM is linked by an opposite, inner or supplemental hinge linkage, not '" +
                    to_string(node.linkage) + "'");
      if (node.type == NodeType::SM && node.linkage != LinkageKind::Slide)
        throw Error(where + ": an SM is linked by a slide linkage");
      if (node.type == NodeType::EP && node.linkage != LinkageKind::Extended)
        throw Error(where + ": an EP is linked by an extended-patch linkage");
      if (hinge && (node.parent_hinge < 1 || node.parent_hinge > 4))
        throw Error(where + ": parent_hinge must be 1..4");
      if (node.host_patch < 1 || node.host_patch > 4)
        throw Error(where + ": host_patch must be 1..4");
      if (node.type == NodeType::SM && (node.slit_patch < 1 || node.slit_patch > 4 ||
                                        node.slit_patch == node.host_patch))
        throw Error(where + ": slit_patch must be 1..4 and differ from host_patch");
    }
    const int expected = parameter_count(node);
    if (static_cast<int>(node.parameters.size()) != expected) {
      const std::string wanted = node.type == NodeType::EP ? "6 to 12 (an even number)" : std::to_string(expected);
      throw Error(where + ": expected " + wanted + " parameters, got " + std::to_string(node.parameters.size()));
    }
  }
}

int LinkageTree::mechanism_count() const {
  int n = 0;
  for (const LinkageNode& node : nodes) n += node.type != NodeType::EP;
  return n;
}

int LinkageTree::extended_patch_count() const {
  int n = 0;
  for (const LinkageNode& node : nodes) n += node.type == NodeType::EP;
  return n;
}

}  // namespace popup
