// The stack walk of a 4-wide BVH (shared/traverse.glsl): nearest first, with a short fixed
// stack, shrinking the accepted distance as hits are found (the while-while structure of
// Aila and Laine 2009, "Understanding the efficiency of ray traversal on GPUs").
//
// GLSL has neither function parameters nor recursion, and a top-level leaf walks a mesh's
// tree, so this file is included once per kind of leaf, with no include guard. Before each
// #include the includer defines
//   WALK_NAME  the name of the walk function;
//   WALK_LEAF  the leaf test: uint WALK_LEAF(first, count, o, d, depth_scale, lo, hi, t_lo,
//              t_hi) returning WALK_ON, WALK_ANSWERED or WALK_GAVE_UP (traverse.glsl);
// both are undefined at the end.
//
// The walk starts at node 0 of `tree` from node_base (the root, an internal node), its
// leaves' first references count from leaf_base. t_lo, t_hi: the widened accepted
// interval. Its iterations count in `steps`, against pc.max_iterations with the list's
// insertions (`spent`) and, for QUERY_HITS, the final fill of the slots. Returns false when
// it ran out of iterations or a leaf gave up.
bool WALK_NAME(utextureBuffer tree, uint node_base, uint leaf_base, SlabRay r, float delta, vec3 o,
               vec3 d, float depth_scale, float lo, float hi, float t_lo, float t_hi) {
  uint stack_node[BVH_STACK_SIZE];
  float stack_t[BVH_STACK_SIZE];
  uint sp = 0u;
  uint cur = 0u;
  float cur_t = 0.0;
  uint reserve = pc.query == QUERY_HITS ? pc.slots : 0u;
  for (; steps + spent + reserve < pc.max_iterations; ++steps) {
    if (cur == BVH_EMPTY) {
      if (sp == 0u) return true;
      --sp;
      cur = stack_node[sp];
      cur_t = stack_t[sp];
    }
    float limit = min(cull_t, t_hi);
    if (cur_t > limit) {  // entered after a hit nearer than this box was found
      cur = BVH_EMPTY;
      continue;
    }
    if ((cur & BVH_LEAF_BIT) != 0u) {
      uint first = (cur & BVH_LEAF_FIRST_MASK) + leaf_base;
      uint count = ((cur & ~BVH_LEAF_BIT) >> BVH_LEAF_COUNT_SHIFT) + 1u;
      uint leaf = WALK_LEAF(first, count, o, d, depth_scale, lo, hi, t_lo, t_hi);
      if (leaf != WALK_ON) return leaf == WALK_ANSWERED;
      cur = BVH_EMPTY;
      continue;
    }
    float t0, t1, t2, t3;
    uint c0, c1, c2, c3;
    int base = int((cur + node_base) * BVH_NODE_TEXELS);
    enter_children(tree, base, delta, r, t_lo, limit, t0, t1, t2, t3, c0, c1, c2, c3);
    // Farther children wait on the stack, nearest on top; the nearest is visited next.
    if (c3 != BVH_EMPTY) {
      stack_node[sp] = c3;
      stack_t[sp] = t3;
      ++sp;
    }
    if (c2 != BVH_EMPTY) {
      stack_node[sp] = c2;
      stack_t[sp] = t2;
      ++sp;
    }
    if (c1 != BVH_EMPTY) {
      stack_node[sp] = c1;
      stack_t[sp] = t1;
      ++sp;
    }
    cur = c0;
    cur_t = t0;
  }
  return cur == BVH_EMPTY && sp == 0u;
}

#undef WALK_NAME
#undef WALK_LEAF
