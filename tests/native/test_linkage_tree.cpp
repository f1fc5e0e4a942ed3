// The linkage tree: parameter counts (the paper's dimension rule), encoding,
// and structural rules.
#include <gtest/gtest.h>

#include "popup/error.h"
#include "popup/linkage_tree.h"
#include "support.h"

namespace popup {
namespace {

LinkageNode node(NodeType type, int parent, LinkageKind kind, int n) {
  LinkageNode x;
  x.type = type;
  x.parent = parent;
  x.linkage = kind;
  x.parameters.assign(static_cast<size_t>(n), 1.0);
  return x;
}

TEST(LinkageTree, Figure9HasNinetyEightParameters) {
  const Design d = testing::example("figure9");
  int pm = 0, vm = 0, sm = 0, ep = 0, hinge_linkages = 0;
  for (const LinkageNode& n : d.tree.nodes) {
    pm += n.type == NodeType::PM;
    vm += n.type == NodeType::VM;
    sm += n.type == NodeType::SM;
    ep += n.type == NodeType::EP;
    hinge_linkages += n.is_hinge_linked();
  }
  EXPECT_EQ(pm, 2);
  EXPECT_EQ(vm, 1);
  EXPECT_EQ(sm, 1);
  EXPECT_EQ(ep, 5);
  EXPECT_EQ(hinge_linkages, 2);
  // 12 x 2 + 13 + 5 + 12 x 5 - 2 x 2
  EXPECT_EQ(d.tree.parameter_count(), 98);
  EXPECT_EQ(d.tree.encode().size(), 98);
  EXPECT_EQ(d.tree.mechanism_count(), 4);
  EXPECT_EQ(d.tree.extended_patch_count(), 5);
}

TEST(LinkageTree, ParameterCountsPerNodeKind) {
  EXPECT_EQ(LinkageTree::parameter_count(node(NodeType::PM, -1, LinkageKind::Root, 0)), 12);
  EXPECT_EQ(LinkageTree::parameter_count(node(NodeType::PM, 0, LinkageKind::Inner, 0)), 10);
  EXPECT_EQ(LinkageTree::parameter_count(node(NodeType::VM, -1, LinkageKind::Root, 0)), 13);
  EXPECT_EQ(LinkageTree::parameter_count(node(NodeType::VM, 0, LinkageKind::Opposite, 0)), 11);
  EXPECT_EQ(LinkageTree::parameter_count(node(NodeType::SM, 0, LinkageKind::Slide, 0)), 5);
  EXPECT_EQ(LinkageTree::parameter_count(node(NodeType::EP, 0, LinkageKind::Extended, 8)), 8);
  EXPECT_EQ(LinkageTree::parameter_count(node(NodeType::EP, 0, LinkageKind::Extended, 12)), 12);
}

TEST(LinkageTree, EncodeDecodeRoundTrip) {
  Design d = testing::example("five_mechanisms");
  Eigen::VectorXd x = d.tree.encode();
  const LinkageTree before = d.tree;
  x *= 1.01;
  d.tree.decode(x);
  ASSERT_EQ(d.tree.nodes.size(), before.nodes.size());
  for (size_t i = 0; i < before.nodes.size(); ++i)
    for (size_t k = 0; k < before.nodes[i].parameters.size(); ++k)
      EXPECT_DOUBLE_EQ(d.tree.nodes[i].parameters[k], 1.01 * before.nodes[i].parameters[k]);
  EXPECT_THROW(d.tree.decode(Eigen::VectorXd::Zero(3)), Error);
}

void expect_structure_error(const LinkageTree& tree, const std::string& fragment) {
  const std::string message = testing::error_message([&] { tree.validate_structure(); });
  EXPECT_NE(message.find(fragment), std::string::npos) << "wanted: " << fragment << "\ngot: " << message;
}

TEST(LinkageTree, StructureRulesAreEnforced) {
  LinkageTree tree;
  expect_structure_error(tree, "empty");
  tree.nodes = {node(NodeType::EP, -1, LinkageKind::Root, 6)};
  expect_structure_error(tree, "first node must be the root");

  tree.nodes = {node(NodeType::PM, -1, LinkageKind::Root, 12), node(NodeType::EP, 0, LinkageKind::Extended, 6),
                node(NodeType::PM, 1, LinkageKind::Inner, 10)};
  tree.nodes[1].host_patch = 1;
  tree.nodes[2].parent_hinge = 1;
  tree.nodes[2].host_patch = 1;
  expect_structure_error(tree, "can only be a leaf");

  tree.nodes = {node(NodeType::PM, -1, LinkageKind::Root, 12), node(NodeType::SM, 0, LinkageKind::Inner, 5)};
  tree.nodes[1].parent_hinge = 1;
  tree.nodes[1].host_patch = 1;
  expect_structure_error(tree, "PM or VM is linked by");

  tree.nodes = {node(NodeType::PM, -1, LinkageKind::Root, 12), node(NodeType::PM, 0, LinkageKind::Inner, 10)};
  tree.nodes[1].parent_hinge = 5;
  tree.nodes[1].host_patch = 1;
  expect_structure_error(tree, "parent_hinge must be 1..4");

  tree.nodes = {node(NodeType::PM, -1, LinkageKind::Root, 12), node(NodeType::PM, 2, LinkageKind::Inner, 10)};
  tree.nodes[1].parent_hinge = 1;
  tree.nodes[1].host_patch = 1;
  expect_structure_error(tree, "must come before it");

  tree.nodes = {node(NodeType::PM, -1, LinkageKind::Root, 11)};
  expect_structure_error(tree, "expected 12 parameters, got 11");

  tree.nodes = {node(NodeType::PM, -1, LinkageKind::Root, 12), node(NodeType::EP, 0, LinkageKind::Extended, 14)};
  tree.nodes[1].host_patch = 1;
  expect_structure_error(tree, "6 to 12");

  tree.nodes = {node(NodeType::PM, -1, LinkageKind::Root, 12), node(NodeType::SM, 0, LinkageKind::Slide, 5)};
  tree.nodes[1].host_patch = 1;
  tree.nodes[1].slit_patch = 1;
  expect_structure_error(tree, "slit_patch must be 1..4 and differ");
}

}  // namespace
}  // namespace popup
