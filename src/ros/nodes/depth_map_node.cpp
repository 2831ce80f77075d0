#include "nodelet_node.h"

int main(int argc, char** argv)
{
  return hfr_egomotion::runNodeletAsNode(argc, argv, "depth", "hfr_egomotion/DepthMapNodelet");
}
