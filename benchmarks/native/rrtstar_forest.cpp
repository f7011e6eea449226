// OMPL's RRTstar in the disc forest with a native C++ validator: the honest anchor of
// benchmarks/rrtx_vs_ompl.py (built and run by that script; needs libompl-dev).
//
// stdin: "x y r" per disc.  argv: seconds start_x start_y goal_x goal_y range
// stdout: one line "vertices <n> seconds <s> cost <c>".
// Validity: a state is valid when it lies in no closed disc; a motion is valid when the closed
// segment misses every closed disc (exact: distance from the centre to the segment > r), the
// same predicate as the Python validator of the benchmark.
#include <ompl/base/MotionValidator.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <vector>

namespace ob = ompl::base;
namespace og = ompl::geometric;

struct Disc { double x, y, r; };
static std::vector<Disc> discs;

static bool segment_free(double ax, double ay, double bx, double by) {
    const double dx = bx - ax, dy = by - ay, dd = dx * dx + dy * dy;
    for (const Disc &c : discs) {
        const double wx = c.x - ax, wy = c.y - ay;
        double t = dd > 0.0 ? (wx * dx + wy * dy) / dd : 0.0;
        t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
        const double ex = wx - t * dx, ey = wy - t * dy;
        if (ex * ex + ey * ey <= c.r * c.r) return false;
    }
    return true;
}

class ExactMotion : public ob::MotionValidator {
public:
    using ob::MotionValidator::MotionValidator;
    bool checkMotion(const ob::State *s1, const ob::State *s2) const override {
        const auto *a = s1->as<ob::RealVectorStateSpace::StateType>();
        const auto *b = s2->as<ob::RealVectorStateSpace::StateType>();
        return segment_free(a->values[0], a->values[1], b->values[0], b->values[1]);
    }
    bool checkMotion(const ob::State *s1, const ob::State *s2, std::pair<ob::State *, double> &) const override {
        return checkMotion(s1, s2);
    }
};

int main(int argc, char **argv) {
    if (argc != 7) { std::cerr << "usage: rrtstar_forest SECONDS SX SY GX GY RANGE < discs\n"; return 2; }
    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
    Disc d;
    while (std::cin >> d.x >> d.y >> d.r) discs.push_back(d);
    auto space = std::make_shared<ob::RealVectorStateSpace>(2);
    ob::RealVectorBounds bounds(2);
    bounds.setLow(-50.0); bounds.setHigh(50.0);
    space->setBounds(bounds);
    auto si = std::make_shared<ob::SpaceInformation>(space);
    si->setStateValidityChecker([](const ob::State *s) {
        const auto *p = s->as<ob::RealVectorStateSpace::StateType>();
        for (const Disc &c : discs) {
            const double ex = p->values[0] - c.x, ey = p->values[1] - c.y;
            if (ex * ex + ey * ey <= c.r * c.r) return false;
        }
        return true;
    });
    si->setMotionValidator(std::make_shared<ExactMotion>(si));
    si->setup();
    ob::ScopedState<> start(space), goal(space);
    start[0] = std::atof(argv[2]); start[1] = std::atof(argv[3]);
    goal[0] = std::atof(argv[4]); goal[1] = std::atof(argv[5]);
    auto pdef = std::make_shared<ob::ProblemDefinition>(si);
    pdef->setStartAndGoalStates(start, goal);
    auto obj = std::make_shared<ob::PathLengthOptimizationObjective>(si);
    obj->setCostThreshold(ob::Cost(0.0));  // never satisfied: plan for the whole time
    pdef->setOptimizationObjective(obj);
    auto planner = std::make_shared<og::RRTstar>(si);
    planner->setRange(std::atof(argv[6]));
    planner->setProblemDefinition(pdef);
    planner->setup();
    const auto t0 = std::chrono::steady_clock::now();
    planner->solve(ob::timedPlannerTerminationCondition(std::atof(argv[1])));
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ob::PlannerData pd(si);
    planner->getPlannerData(pd);
    std::cout << "vertices " << pd.numVertices() << " seconds " << el << " cost " << planner->bestCost().value() << "\n";
    return 0;
}
