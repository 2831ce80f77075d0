#include "nodelet_node.h"

int main(int argc, char** argv)
{
  return hfr_egomotion::runNodeletAsNode(argc, argv, "dds_bridge", "hfr_egomotion/DdsBridgeNodelet");
}
