#include "nodelet_node.h"

int main(int argc, char** argv)
{
  return hfr_egomotion::runNodeletAsNode(argc, argv, "translational_flow", "hfr_egomotion/TranslationalFlowNodelet");
}
