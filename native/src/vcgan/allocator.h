// A caching CPU allocator for libtorch. Training allocates and frees the same large buffers (39 MB
// activations and gradients of the VAE's fully connected layers) every iteration; glibc returns such
// blocks to the kernel and faults fresh pages in on the next allocation, which on this project's
// machines costs more than the matrix product that fills them (measured: a [128 x 128] x [128 x
// 75,879] product 145 ms into a new tensor, 32 ms into a reused one). Blocks of 1 MB and more are
// kept on free lists by size and reused. Private to autodt_vcgan.
#pragma once

namespace autodt::vcgan {

// Installs the allocator as libtorch's CPU allocator (once; later calls do nothing).
void install_caching_allocator();

}  // namespace autodt::vcgan
