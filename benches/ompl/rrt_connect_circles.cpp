// OMPL's RRTConnect on OMPL's 70-circle world, timed per solve, for `natmo bench rrt`.
//
// Build: scripts/build-ompl-bench.sh (g++ against the system OMPL, `pkg-config ompl`).
// Run:   rrt_connect_circles OBSTACLES QUERIES [--query I | --queries N] [--reps R]
//                            [--seed S] [--range D] [--eps E] [--time T] [--warmup W]
//                            [--motion exact|discrete]
//
// The problem, stated so that natmo's side can be set up identically:
// - the plane is R^2 bounded by the circles' bounding box (min/max of x -+ r and y -+ r), the
//   bounds OMPL's own 2dcircles tests use;
// - a state is valid when it lies in the bounds and, for every circle, |q - c| - r > eps;
// - a motion a -> b is valid when b is valid and, for every circle, the distance from c to the
//   closed segment [a, b], minus r, exceeds eps. This is exact (closed form, no resolution):
//   the segment version of the state test, so nothing is ever stepped over
//   (`--motion discrete` instead keeps OMPL's default motion validator, which checks states
//   along the segment at the resolution 0.002 of the space's extent that OMPL's 2dcircles
//   tests set: not exact, and the setting most OMPL figures for this world come from);
// - RRTConnect with the given range (default: OMPL's own, 0.2 of the space's maximum extent),
//   no intermediate states, default nearest-neighbour structure;
// - only Planner::solve() is timed; nothing simplifies the path.
//
// Seeding: OMPL's global seed is set once from --seed (it fixes the nearest-neighbour
// structures' own generators); the sampler of repetition k of query i draws from its own
// generator, seeded with seed + 1000 * i + k (warm-ups: + 500 + j), so every (query, repetition) has its own stream.
//
// Output: one JSON object per line on stdout. The first is {"ompl": {...}} with the version
// and the setup; then one {"query", "rep", "seed", "status", "time_s", "length", "states"} per
// timed solve.

#include <ompl/base/MotionValidator.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/config.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace
{
    struct Disk
    {
        double x, y, r;
    };

    struct Query
    {
        double sx, sy, gx, gy;
    };

    [[noreturn]] void die(const std::string &msg)
    {
        std::cerr << "rrt_connect_circles: " << msg << std::endl;
        std::exit(2);
    }

    // OMPL's circle file: two header lines, then "id x y r" rows.
    std::vector<Disk> readDisks(const std::string &path)
    {
        std::ifstream in(path);
        if (!in)
            die(path + ": cannot open");
        std::string line;
        std::getline(in, line);
        std::getline(in, line);
        std::vector<Disk> out;
        while (std::getline(in, line))
        {
            std::istringstream row(line);
            int id;
            Disk d{};
            if (!(row >> id))
                continue;  // blank line
            if (!(row >> d.x >> d.y >> d.r) || !(d.r > 0.0))
                die(path + ": bad circle row \"" + line + "\"");
            out.push_back(d);
        }
        if (out.empty())
            die(path + ": no circles");
        return out;
    }

    // OMPL's query file: "i start: x y" then "i goal: x y".
    std::vector<Query> readQueries(const std::string &path)
    {
        std::ifstream in(path);
        if (!in)
            die(path + ": cannot open");
        std::vector<Query> out;
        std::string id, tag;
        Query q{};
        while (in >> id >> tag >> q.sx >> q.sy)
        {
            if (tag != "start:")
                die(path + ": expected \"start:\" in query " + id);
            if (!(in >> id >> tag >> q.gx >> q.gy) || tag != "goal:")
                die(path + ": expected \"goal:\" in query " + id);
            out.push_back(q);
        }
        if (out.empty())
            die(path + ": no queries");
        return out;
    }

    const double *xy(const ob::State *s)
    {
        return s->as<ob::RealVectorStateSpace::StateType>()->values;
    }

    class OutsideDisks : public ob::StateValidityChecker
    {
    public:
        OutsideDisks(const ob::SpaceInformationPtr &si, const std::vector<Disk> &disks, double eps)
          : ob::StateValidityChecker(si), disks_(disks), eps_(eps)
        {
        }

        bool isValid(const ob::State *s) const override
        {
            if (!si_->satisfiesBounds(s))
                return false;
            const double *p = xy(s);
            for (const Disk &d : disks_)
            {
                double dx = p[0] - d.x, dy = p[1] - d.y;
                if (std::sqrt(dx * dx + dy * dy) - d.r <= eps_)
                    return false;
            }
            return true;
        }

        double clearance(const ob::State *s) const override
        {
            const double *p = xy(s);
            double best = std::numeric_limits<double>::infinity();
            for (const Disk &d : disks_)
                best = std::min(best, std::hypot(p[0] - d.x, p[1] - d.y) - d.r);
            return best;
        }

    private:
        std::vector<Disk> disks_;
        double eps_;
    };

    // The exact segment test: the closest point of [a, b] to each centre.
    class SegmentOutsideDisks : public ob::MotionValidator
    {
    public:
        SegmentOutsideDisks(const ob::SpaceInformationPtr &si, const std::vector<Disk> &disks, double eps)
          : ob::MotionValidator(si), disks_(disks), eps_(eps)
        {
        }

        bool checkMotion(const ob::State *s1, const ob::State *s2) const override
        {
            if (!si_->isValid(s2))
            {
                ++invalid_;
                return false;
            }
            const double *a = xy(s1), *b = xy(s2);
            double ux = b[0] - a[0], uy = b[1] - a[1];
            double uu = ux * ux + uy * uy;
            for (const Disk &d : disks_)
            {
                double t = uu > 0.0 ? ((d.x - a[0]) * ux + (d.y - a[1]) * uy) / uu : 0.0;
                t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
                double dx = a[0] + t * ux - d.x, dy = a[1] + t * uy - d.y;
                if (std::sqrt(dx * dx + dy * dy) - d.r <= eps_)
                {
                    ++invalid_;
                    return false;
                }
            }
            ++valid_;
            return true;
        }

        // The first parameter at which the segment enters a disk grown by eps (the smaller
        // root of |a + t u - c|^2 = (r + eps)^2), and the state just before it.
        bool checkMotion(const ob::State *s1, const ob::State *s2,
                         std::pair<ob::State *, double> &lastValid) const override
        {
            const double *a = xy(s1), *b = xy(s2);
            double ux = b[0] - a[0], uy = b[1] - a[1];
            double uu = ux * ux + uy * uy;
            double first = 2.0;  // none
            for (const Disk &d : disks_)
            {
                double fx = a[0] - d.x, fy = a[1] - d.y;
                double rr = (d.r + eps_) * (d.r + eps_);
                double c = fx * fx + fy * fy - rr;
                if (c <= 0.0)
                {
                    first = 0.0;
                    break;
                }
                if (uu == 0.0)
                    continue;
                double h = fx * ux + fy * uy;
                double disc = h * h - uu * c;
                if (disc < 0.0)
                    continue;
                double t = (-h - std::sqrt(disc)) / uu;
                if (t >= 0.0 && t <= 1.0 && t < first)
                    first = t;
            }
            if (first > 1.0 && si_->satisfiesBounds(s2))
            {
                ++valid_;
                return true;
            }
            double t = first > 1.0 ? 1.0 : first;
            lastValid.second = std::max(0.0, t - 1e-9);
            if (lastValid.first != nullptr)
                si_->getStateSpace()->interpolate(s1, s2, lastValid.second, lastValid.first);
            ++invalid_;
            return false;
        }

    private:
        std::vector<Disk> disks_;
        double eps_;
    };

    // Uniform in the bounds, from a generator seeded per (query, repetition).
    class SeededSampler : public ob::RealVectorStateSampler
    {
    public:
        SeededSampler(const ob::StateSpace *space, std::uint_fast32_t seed) : ob::RealVectorStateSampler(space)
        {
            rng_.setLocalSeed(seed);
        }
    };

    const char *statusName(ob::PlannerStatus s)
    {
        switch (ob::PlannerStatus::StatusType(s))
        {
            case ob::PlannerStatus::EXACT_SOLUTION:
                return "exact";
            case ob::PlannerStatus::APPROXIMATE_SOLUTION:
                return "approximate";
            case ob::PlannerStatus::TIMEOUT:
                return "timeout";
            case ob::PlannerStatus::INVALID_START:
                return "invalid_start";
            case ob::PlannerStatus::INVALID_GOAL:
                return "invalid_goal";
            default:
                return "other";
        }
    }

    double number(const std::string &flag, const char *v)
    {
        char *end = nullptr;
        double x = std::strtod(v, &end);
        if (end == v || *end != '\0' || !std::isfinite(x))
            die(flag + ": not a number: \"" + v + "\"");
        return x;
    }
}  // namespace

int main(int argc, char **argv)
{
    std::vector<std::string> pos;
    long query = -1, nqueries = 10, reps = 20, warmup = 3;
    double seed = 1, range = -1, eps = 0, timeLimit = 5;
    std::string motion = "exact";
    for (int i = 1; i < argc; ++i)
    {
        std::string a = argv[i];
        auto next = [&]() -> const char * {
            if (i + 1 >= argc)
                die(a + ": missing value");
            return argv[++i];
        };
        if (a == "--query")
            query = long(number(a, next()));
        else if (a == "--queries")
            nqueries = long(number(a, next()));
        else if (a == "--reps")
            reps = long(number(a, next()));
        else if (a == "--warmup")
            warmup = long(number(a, next()));
        else if (a == "--seed")
            seed = number(a, next());
        else if (a == "--range")
            range = number(a, next());
        else if (a == "--eps")
            eps = number(a, next());
        else if (a == "--time")
            timeLimit = number(a, next());
        else if (a == "--motion")
        {
            motion = next();
            if (motion != "exact" && motion != "discrete")
                die("--motion: \"" + motion + "\": expected exact or discrete");
        }
        else if (a.rfind("--", 0) == 0)
            die(a + ": unknown flag");
        else
            pos.push_back(a);
    }
    if (pos.size() != 2)
        die("usage: rrt_connect_circles OBSTACLES QUERIES [--query I | --queries N] [--reps R] [--seed S] "
            "[--range D] [--eps E] [--time T] [--warmup W] [--motion exact|discrete]");
    if (reps < 1 || nqueries < 1 || warmup < 0 || eps < 0 || !(timeLimit > 0) || seed < 0)
        die("--reps and --queries must be >= 1, --warmup, --eps and --seed >= 0, --time > 0");

    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    ompl::RNG::setSeed(std::uint_fast32_t(seed) + 1);  // OMPL refuses the seed 0

    std::vector<Disk> disks = readDisks(pos[0]);
    std::vector<Query> queries = readQueries(pos[1]);
    long q0 = query >= 0 ? query : 0;
    long q1 = query >= 0 ? query + 1 : std::min<long>(nqueries, long(queries.size()));
    if (q0 >= long(queries.size()))
        die("--query " + std::to_string(query) + ": the file has " + std::to_string(queries.size()) + " queries");

    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (const Disk &d : disks)
    {
        lo[0] = std::min(lo[0], d.x - d.r);
        lo[1] = std::min(lo[1], d.y - d.r);
        hi[0] = std::max(hi[0], d.x + d.r);
        hi[1] = std::max(hi[1], d.y + d.r);
    }
    auto space = std::make_shared<ob::RealVectorStateSpace>(2);
    ob::RealVectorBounds bounds(2);
    for (int k = 0; k < 2; ++k)
    {
        bounds.setLow(k, lo[k]);
        bounds.setHigh(k, hi[k]);
    }
    space->setBounds(bounds);
    std::uint_fast32_t samplerSeed = 0;
    space->setStateSamplerAllocator(
        [&samplerSeed](const ob::StateSpace *s) { return std::make_shared<SeededSampler>(s, samplerSeed); });
    auto si = std::make_shared<ob::SpaceInformation>(space);
    si->setStateValidityChecker(std::make_shared<OutsideDisks>(si, disks, eps));
    if (motion == "exact")
        si->setMotionValidator(std::make_shared<SegmentOutsideDisks>(si, disks, eps));
    else
        si->setStateValidityCheckingResolution(0.002);
    si->setup();

    auto planner = std::make_shared<og::RRTConnect>(si);
    if (range > 0)
        planner->setRange(range);
    planner->setup();  // with no range given, OMPL picks its default here

    std::printf("{\"ompl\": {\"version\": \"%d.%d.%d\", \"planner\": \"%s\", \"circles\": %zu, "
                "\"bounds\": {\"lo\": [%.17g, %.17g], \"hi\": [%.17g, %.17g]}, \"range\": %.17g, "
                "\"eps\": %.17g, \"time_limit_s\": %.17g, \"reps\": %ld, \"warmup\": %ld, \"seed\": %.0f, "
                "\"motion_validator\": \"%s\", \"simplification\": \"none\"}}\n",
                OMPL_MAJOR_VERSION, OMPL_MINOR_VERSION, OMPL_PATCH_VERSION, planner->getName().c_str(),
                disks.size(), lo[0], lo[1], hi[0], hi[1], planner->getRange(), eps, timeLimit, reps, warmup,
                seed, motion == "exact" ? "exact segment-disk distance" : "OMPL discrete, resolution 0.002");

    ob::ScopedState<> start(space), goal(space);
    for (long qi = q0; qi < q1; ++qi)
    {
        const Query &q = queries[qi];
        start[0] = q.sx;
        start[1] = q.sy;
        goal[0] = q.gx;
        goal[1] = q.gy;
        for (long k = -warmup; k < reps; ++k)
        {
            // Untimed: a fresh problem and an empty planner.
            // Repetition k draws from seed + 1000 i + k; warm-ups from seed + 1000 i + 500 + j.
            samplerSeed = std::uint_fast32_t(seed) + 1000u * std::uint_fast32_t(qi) +
                          (k < 0 ? 500u + std::uint_fast32_t(k + warmup) : std::uint_fast32_t(k));
            planner->clear();
            auto pdef = std::make_shared<ob::ProblemDefinition>(si);
            pdef->setStartAndGoalStates(start, goal);
            planner->setProblemDefinition(pdef);
            auto ptc = ob::timedPlannerTerminationCondition(timeLimit);

            auto t0 = std::chrono::steady_clock::now();
            ob::PlannerStatus st = planner->solve(ptc);
            auto t1 = std::chrono::steady_clock::now();

            if (k < 0)
                continue;
            double length = 0;
            std::size_t states = 0;
            if (pdef->hasSolution())
            {
                auto *path = pdef->getSolutionPath()->as<og::PathGeometric>();
                length = path->length();
                states = path->getStateCount();
            }
            std::printf("{\"query\": %ld, \"rep\": %ld, \"seed\": %lu, \"status\": \"%s\", \"time_s\": %.9g, "
                        "\"length\": %.17g, \"states\": %zu}\n",
                        qi, k, (unsigned long)samplerSeed, statusName(st),
                        std::chrono::duration<double>(t1 - t0).count(), length, states);
        }
    }
    return 0;
}
