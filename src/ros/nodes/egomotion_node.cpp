#include "nodelet_node.h"

int main(int argc, char** argv)
{
  return hfr_egomotion::runNodeletAsNode(argc, argv, "egomotion", "hfr_egomotion/EgomotionNodelet");
}
