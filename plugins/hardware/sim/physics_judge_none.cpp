// The physics judge where MuJoCo was not found when the build was configured: SimHardware
// refuses `judge: physics` and `both` before it gets here; this keeps the type linkable.

#include "physics_judge.hpp"
#include "pretouch/core/error.hpp"

namespace pretouch::sim {

struct PhysicsJudge::Impl {
  std::string xml;
};

PhysicsJudge::PhysicsJudge(const Scene&, const GripperModel&, const PhysicsJudgeParams&) {
  throw Error("physics judge: this build has no MuJoCo (install libmujoco-dev and reconfigure)");
}
PhysicsJudge::~PhysicsJudge() = default;
const std::string& PhysicsJudge::mjcf() const {
  return impl_->xml;
}
PhysicsJudgement PhysicsJudge::judge(const std::vector<Pose>&, const GraspCandidate&) {
  throw Error("physics judge: this build has no MuJoCo");
}

}  // namespace pretouch::sim
