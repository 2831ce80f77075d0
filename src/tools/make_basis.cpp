// make_basis: builds a basis flow file for a camera described by a sequence folder, from
// analytic flows under an assumed scene (constant depth, ground plane, or the mean
// ground-truth inverse depth of a training sequence).
#include <iostream>

#include "cli.h"
#include "hfr_egomotion/runtime/basis_flow.h"
#include "hfr_egomotion/data/sequence_io.h"

using namespace hfr_egomotion;

namespace
{
const char* const kUsage = R"(usage: make_basis SEQUENCE_DIR --out FILE [options]
  The camera intrinsics and the base-to-camera transform come from SEQUENCE_DIR.
  --format F                     render (default), 7scenes, tum, kitti or euroc
  --dof pioneer|6dof|LIST        degrees of freedom (default pioneer = vx,wy,wz)
  --grid COLSxROWS               grid nodes (default 33x33: 32x32 cells)
  translational scene, one of:
  --constant-depth M             constant depth (default, 2.0 m)
  --ground-plane                 flat floor under base_link; rays above it use --max-range
  --mean-depth                   mean ground-truth inverse depth of SEQUENCE_DIR
  --max-range M                  farthest range for --ground-plane (default 10)
  --frames A:B                   frames used by --mean-depth (default all)
)";
}

int main(int argc, char** argv)
{
  try
  {
    const cli::Args args(argc, argv, { "format", "fps", "out", "dof", "grid", "constant-depth", "max-range", "frames" },
                         { "ground-plane", "mean-depth" });
    if (args.help() || args.positional().size() != 1 || !args.has("out"))
    {
      std::cout << kUsage;
      return args.help() ? 0 : 2;
    }
    const std::string dir = args.positional()[0];
    const std::unique_ptr<FrameSource> source = openSequence(dir, args.str("format", "render"), args.num("fps", 30.0));
    const FrameSource& seq = *source;
    const std::vector<Dof> dofs = parseDofs(args.str("dof", "pioneer"));
    int cols = 33, rows = 33;
    if (args.has("grid") && std::sscanf(args.str("grid").c_str(), "%dx%d", &cols, &rows) != 2)
      throw std::invalid_argument("--grid expects COLSxROWS");
    const PinholeCamera& cam = seq.info().camera;
    std::function<double(double, double)> rho;
    std::vector<float> rel_var;
    std::string provenance;
    if (args.has("mean-depth"))
    {
      int a = 0, b = 0;
      cli::frameRange(args, "frames", seq.size(), a, b, 1);
      InverseDepthGrid grid(cols, rows, cam.width, cam.height);
      cli::Progress progress("mean inverse depth", b - a + 1);
      for (int k = a; k <= b; ++k)
      {
        grid.add(seq.depth(k));
        progress.update(k - a + 1);
      }
      rho = grid.field();
      rel_var = grid.relativeVariance();
      provenance = "analytic flows with the mean ground-truth inverse depth of frames " + std::to_string(a) + "-" +
                   std::to_string(b) + " of " + dir;
    }
    else if (args.has("ground-plane"))
    {
      rho = groundPlaneInverseDepth(cam, seq.info().T_base_camera, args.num("max-range", 10.0));
      provenance = "analytic flows, ground plane under base_link, max range " + args.str("max-range", "10") + " m";
    }
    else
    {
      const double d = args.num("constant-depth", 2.0);
      rho = constantInverseDepth(d);
      provenance = "analytic flows, constant depth " + std::to_string(d) + " m";
    }
    BasisFlowField f = BasisFlowField::analytic(cam, seq.info().T_base_camera, dofs, cols, rows, rho, provenance);
    f.translation_rel_var = rel_var;
    f.save(args.str("out"));
    std::cout << "wrote basis (" << f.numDofs() << " DOF, " << cols << "x" << rows << " grid) to " << args.str("out")
              << ": " << provenance << "\n";
    return 0;
  }
  catch (const std::exception& e)
  {
    std::cerr << "make_basis: " << e.what() << "\n";
    return 1;
  }
}
