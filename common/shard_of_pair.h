// The shard rule, stated once: pair i (0-based, in design order) of a design split into N
// shards belongs to shard (i mod N) + 1 (shards are 1-based: the Slurm array index).
// `percal render --shard K/N` renders the pairs of shard K; the Slurm plan lists them.
#pragma once

namespace percal::common {

// The shard (1..shard_count) that owes pair `pair_index`; shard_count >= 1.
inline int ShardOfPair(int pair_index, int shard_count) { return pair_index % shard_count + 1; }

}  // namespace percal::common
