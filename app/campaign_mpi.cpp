// seqalloc campaign --mpi — rank 0 writes the database, the other ranks take runs dynamically.
//
// Every rank reads the campaign file and loads the plugins itself (the expansion is
// deterministic, so all ranks agree on run numbers). Rank 0 finds the missing runs, then
// answers each worker's message — the results of its last chunk — with the next chunk of
// run indices, or an empty chunk to stop. A worker simulates its chunk with a local
// BatchRunner (--threads threads). Results travel as raw bytes: ranks must share the
// binary and the architecture (as in any one Slurm job). With one rank, rank 0 runs alone.
#include <fmt/format.h>
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>
#include <thread>
#include <type_traits>

#include "app/campaign_exec.hpp"
#include "app/cli.hpp"
#include "app/policy_options.hpp"

namespace seqalloc::cli {

namespace {
constexpr int kTagResults =
    1;                        // worker -> 0: results of the last chunk (may be none) = ask for more
constexpr int kTagChunk = 2;  // 0 -> worker: run indices (none = stop)
constexpr int kInFlight = 2;  // requests each worker keeps open (one chunk ahead)

static_assert(std::is_trivially_copyable_v<RunResult>);
struct Packed {
    std::uint64_t run_index;
    double wall_time_s;
    double instance_bound;
    RunResult result;
};
static_assert(std::is_trivially_copyable_v<Packed>);

struct MpiSession {
    MpiSession() {
        int inited = 0;
        MPI_Initialized(&inited);
        // OpenMPI spins at full speed in a blocking call unless it knows the cores are
        // shared; they are (rank 0 and the workers' threads): yield while waiting, unless the
        // user chose otherwise (the environment, or a file of MCA parameters, wins).
        ::setenv("OMPI_MCA_mpi_yield_when_idle", "1", 0);
        if (!inited) MPI_Init(nullptr, nullptr);
    }
    ~MpiSession() {
        int fin = 0;
        MPI_Finalized(&fin);
        if (!fin) MPI_Finalize();
    }
};

std::vector<std::uint64_t> receive_chunk() {
    MPI_Status st;
    MPI_Probe(0, kTagChunk, MPI_COMM_WORLD, &st);
    int n = 0;
    MPI_Get_count(&st, MPI_UINT64_T, &n);
    std::vector<std::uint64_t> chunk(static_cast<std::size_t>(n));
    MPI_Recv(chunk.data(), n, MPI_UINT64_T, 0, kTagChunk, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    return chunk;
}

// A worker keeps two requests in flight (kInFlight): the next chunk is there when this one is
// done, so it does not wait (OpenMPI's MPI_Probe spins while it waits) for rank 0's answer.
// Each request is answered by one chunk; the first empty one means all later ones are empty.
void worker(const PreparedCampaign& prep, int threads) {
    BatchRunner runner(prep.scenarios, prep.policies, threads);
    std::vector<Packed> out;
    const auto send = [&] {
        MPI_Send(out.data(), static_cast<int>(out.size() * sizeof(Packed)), MPI_BYTE, 0,
                 kTagResults, MPI_COMM_WORLD);
    };
    for (int i = 0; i < kInFlight; ++i) send();
    for (;;) {
        const std::vector<std::uint64_t> chunk = receive_chunk();
        if (chunk.empty()) {
            for (int i = 1; i < kInFlight; ++i) receive_chunk();  // the other stops
            return;
        }
        std::vector<Job> jobs;
        for (auto i : chunk) jobs.push_back(prep.job_of(i));
        out.clear();
        std::size_t k = 0;
        runner.run(jobs, [&](const JobResult& r) {
            out.push_back(Packed{chunk[k++], r.wall_time_s, r.instance_bound, r.result});
        });
        send();
    }
}

// The next worker's results, waited for without spinning. OpenMPI's blocking calls (MPI_Probe,
// MPI_Recv, MPI_Waitany) poll a core at 100 % while they wait, and rank 0 mostly waits: at -np 2
// on 2 cores it took the core the worker needed. So it polls with MPI_Iprobe and sleeps between
// polls, 10 us doubling up to 200 us (a worker has its next chunk already: see worker()).
MPI_Status wait_for_results() {
    constexpr auto kLongestPause = std::chrono::microseconds(200);
    auto pause = std::chrono::microseconds(10);
    for (;;) {
        int arrived = 0;
        MPI_Status st;
        MPI_Iprobe(MPI_ANY_SOURCE, kTagResults, MPI_COMM_WORLD, &arrived, &st);
        if (arrived) return st;
        std::this_thread::sleep_for(pause);
        pause = std::min(2 * pause, kLongestPause);
    }
}

// Rank 0 with workers: hands out chunks of writer.todo() on demand and writes what comes back.
void serve_workers(CampaignWriter& writer, int workers, int threads, Progress& progress) {
    const auto& todo = writer.todo();
    auto cursor = todo.begin();  // the next run to hand out
    std::size_t next = 0, done = 0;
    int stopped = 0;
    std::vector<Packed> in;
    while (stopped < kInFlight * workers) {
        MPI_Status st = wait_for_results();
        int bytes = 0;
        MPI_Get_count(&st, MPI_BYTE, &bytes);
        in.resize(static_cast<std::size_t>(bytes) / sizeof(Packed));
        MPI_Recv(in.data(), bytes, MPI_BYTE, st.MPI_SOURCE, kTagResults, MPI_COMM_WORLD,
                 MPI_STATUS_IGNORE);
        // Hand out the next chunk first, so the worker simulates while we write.
        const std::size_t left = todo.size() - next;
        const std::size_t n = std::min<std::size_t>(
            left, std::clamp<std::size_t>(left / (4 * static_cast<std::size_t>(workers)), 1,
                                          64 * static_cast<std::size_t>(threads)));
        std::vector<std::uint64_t> chunk(n);
        for (auto& run : chunk) run = *cursor++;
        next += n;
        MPI_Send(chunk.data(), static_cast<int>(chunk.size()), MPI_UINT64_T, st.MPI_SOURCE,
                 kTagChunk, MPI_COMM_WORLD);
        if (chunk.empty()) ++stopped;
        for (const Packed& p : in)
            writer.add(p.run_index, p.result, p.wall_time_s, p.instance_bound);
        done += in.size();
        progress.update(done);
    }
}
}  // namespace

int run_campaign_mpi(const std::string& file, const std::string& db, Shard shard, int threads,
                     bool json, bool quiet) {
    MpiSession session;
    int rank = 0, size = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);

    // Every rank prepares; a bad file fails identically everywhere (status is agreed anyway).
    std::optional<PreparedCampaign> prep;
    std::string error;
    int ok = 1;
    try {
        prep.emplace(prepare_campaign(file, shard));
    } catch (const std::exception& e) {
        error = e.what();
        ok = 0;
    }
    int all_ok = 0;
    MPI_Allreduce(&ok, &all_ok, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    if (!all_ok) {
        if (!ok && rank == 0) throw InputError(error);
        return kExitInput;
    }

    if (rank != 0) {
        int go = 0;
        MPI_Bcast(&go, 1, MPI_INT, 0, MPI_COMM_WORLD);
        if (go) worker(*prep, threads);
        return go ? kExitOk : kExitInput;
    }

    // Rank 0: the writer.
    std::unique_ptr<ResultStore> store;
    std::unique_ptr<CampaignWriter> writer;
    int go = 1;
    try {
        check_stream_layout(prep->campaign, db);
        store = open_store(db);
        writer = std::make_unique<CampaignWriter>(*prep, *store, command_line());
    } catch (...) {
        go = 0;
        MPI_Bcast(&go, 1, MPI_INT, 0, MPI_COMM_WORLD);
        throw;
    }
    MPI_Bcast(&go, 1, MPI_INT, 0, MPI_COMM_WORLD);
    note_missing_policies(*prep);

    const double t0 = now_seconds();
    Progress progress("campaign", writer->todo().size(), !quiet);
    if (size == 1)
        run_local(*prep, *writer, threads, progress);
    else
        serve_workers(*writer, size - 1, threads, progress);
    writer->flush();
    progress.finish();
    print_campaign_summary(*prep, *writer, store->path(), now_seconds() - t0, threads, size, json);
    return kExitOk;
}

}  // namespace seqalloc::cli
