// Hierarchical fallback (`--fallback hierarchical`, the default; `gather` is thesis 3.4's
// full gather at once). A pixel the 1/8-resolution interpolation cannot serve first tries
// samples gathered at 1/2 resolution (HIER_BLOCK0) and then at its own pixel
// (HIER_BLOCK1 = 1), each gathered only where pixels failed: the failed pixel with the
// lowest index in a block of the level claims the block and is
// gathered at (atomicMin, so the result does not depend on the order in which the GPU runs
// the pixels; a first-come claim made two renders of one frame differ); the
// block's other failed pixels, and those of the neighbouring blocks, interpolate from it
// with the same geometric tests as the 1/8 interpolation (thresholds scaled to the
// level's spacing). Only pixels that no level can serve get the full gather.
//
// One storage buffer `hier` (uints):
//   [0, HIER_HEADER): counters (HC_*) and five indirect-dispatch argument triples (HA_*);
//   per level L: a block table (4 uints per block: the claiming pixel's index, or
//   HIER_UNCLAIMED, then the gathered irradiance as float bits) and a list of claimed
//   blocks; then the lists of pixels still to resolve at level 1 and left for the full
//   gather. The order of every list depends on scheduling; nothing computed from a list
//   entry depends on its position in it.
// Every frame (Indirect::record_interpolate) the header is cleared to 0 and both block
// tables to HIER_UNCLAIMED (0xffffffff: no pixel index reaches it, images are far smaller).
// Include after frame.glsl (or indirect_common.glsl, which includes it).

layout(set = 1, binding = BINDING_IND_HIER, std430) buffer Hier { uint hier[]; };

int hier_block(int level) { return level == 0 ? HIER_BLOCK0 : HIER_BLOCK1; }

uvec2 hier_blocks(int level) {
    uint b = uint(hier_block(level));
    return (uvec2(frame.screen.xy) + b - 1u) / b;
}

uint hier_count(int level) {
    uvec2 n = hier_blocks(level);
    return n.x * n.y;
}

uint hier_pixels() { return uint(frame.screen.x) * uint(frame.screen.y); }

// Offsets (in uints) of the two block tables, the two block lists and the pixel lists.
uint hier_table(int level) {
    return level == 0 ? uint(HIER_HEADER) : uint(HIER_HEADER) + 4u * hier_count(0);
}
uint hier_block_list(int level) {
    uint b0 = uint(HIER_HEADER) + 4u * (hier_count(0) + hier_count(1));
    return level == 0 ? b0 : b0 + hier_count(0);
}
uint hier_pixel_list(int k) { // k = 1: resolve at level 1; k = 2: full gather
    uint l1 = hier_block_list(1) + hier_count(1);
    return k == 1 ? l1 : l1 + hier_pixels();
}

uint pixel_index(ivec2 p) { return uint(p.y) * uint(frame.screen.x) + uint(p.x); }
ivec2 pixel_of(uint i) {
    uint w = uint(frame.screen.x);
    return ivec2(i % w, i / w);
}

// The failed pixel of lowest index in its block at `level` claims the block (and is
// gathered at); the first claim to arrive lists the block.
void hier_claim(int level, ivec2 p) {
    int b = hier_block(level);
    uint k = uint(p.y / b) * hier_blocks(level).x + uint(p.x / b);
    if (atomicMin(hier[hier_table(level) + 4u * k], pixel_index(p)) == HIER_UNCLAIMED) {
        uint slot = atomicAdd(hier[HC_BLOCKS0 + level], 1u);
        hier[hier_block_list(level) + slot] = k;
    }
}

void hier_append(int k, ivec2 p) {
    uint slot = atomicAdd(hier[k == 1 ? HC_LIST1 : HC_LIST2], 1u);
    hier[hier_pixel_list(k) + slot] = pixel_index(p);
}
