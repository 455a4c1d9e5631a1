// A caching CPU allocator for libtorch. Training allocates and frees the same large buffers (39 MB
// activations and gradients of the VAE's fully connected layers) every iteration; glibc returns such
// blocks to the kernel and faults fresh pages in on the next allocation, which on this project's
// machines costs more than the matrix product that fills them (measured: a [128 x 128] x [128 x
// 75,879] product 145 ms into a new tensor, 32 ms into a reused one). Blocks of 1 MB and more are
// kept on free lists by size and reused (and freed when a block of another size cannot be made).
// Private to autodt_vcgan.
#pragma once

namespace autodt::vcgan {

// Installs the allocator as libtorch's CPU allocator (once; later calls do nothing), after
// autodt::prepare_blas_buffers (both come before the networks' first use). An allocation that fails
// with the cache emptied throws autodt::OutOfMemory naming its size. Throws OutOfMemory.
void install_caching_allocator();

}  // namespace autodt::vcgan
