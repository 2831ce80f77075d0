#include "nodelet_node.h"

int main(int argc, char** argv)
{
  return hfr_egomotion::runNodeletAsNode(argc, argv, "gradients", "hfr_egomotion/GradientNodelet");
}
