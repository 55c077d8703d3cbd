-- Campaign progress and provenance: runs stored per campaign and experiment, and every
-- invocation (resume, shard, merge input) with its git commit, dirty flag and build.
--   sqlite3 -header -column results/seqalloc.db < results/queries/campaign_progress.sql
SELECT campaign_name, experiment, COUNT(*) AS runs, MIN(run_index) AS first_index, MAX(run_index) AS last_index
FROM campaign_run GROUP BY campaign_name, experiment ORDER BY campaign_name, MIN(run_index);
SELECT campaign_id, name, kind, created_at, substr(git_commit, 1, 12) AS git_commit, git_dirty, compiler, build_type,
       (SELECT COUNT(*) FROM run r WHERE r.campaign_id = c.campaign_id) AS runs_written
FROM campaign c ORDER BY campaign_id;
