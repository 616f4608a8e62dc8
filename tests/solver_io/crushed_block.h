#pragma once
// A coupled scene that moves everything the coupled hand-over moves (test_cuda_coupled.cpp,
// test_transport_runs.cpp): conversion with shrinkage of radii, bond radii and rest lengths, and
// bonds breaking under two platens.
namespace pbpm::test {

// 6 x 6 x 6 bonded block of 130 um particles, every particle exposed (4 pi r0^2), mass scaling 1e6
// (~100 mechanical steps per transport step), default bonds (30 MPa) and two steel platens closing
// at 1 mm/s each: by 0.3 s the block is at 26 % of its mass with 16 % of its bonds broken (CPU).
inline const char* kCrushedBlock = R"(
format_version = 1
[physics]
thermal = true
chemistry = true
shrinkage = true
particle_contacts = true
[[particle_material]]
name = "wood"
[[particle_material]]
name = "steel"
density = 7800.0
youngs_modulus = 210e9
[[block]]
size = [6, 6, 6]
radius = 130e-6
spacing = 262e-6
bond_radius = 60e-6
bond_reach = 1.5
jitter = 5e-6
seed = 7
[[wall]]
point = [-1e-2, 0.0, 0.0]
normal = [1.0, 0.0, 0.0]
velocity = [1e-3, 0.0, 0.0]
material = "steel"
touch = true
[[wall]]
point = [1e-2, 0.0, 0.0]
normal = [-1.0, 0.0, 0.0]
velocity = [-1e-3, 0.0, 0.0]
material = "steel"
touch = true
[thermal]
dt_fraction_of_limit = 0.5
bed_temperature = 1173.0
external_area = "sphere"
[time]
dt_fraction_of_critical = 0.5
end_time = 0.3
mass_scaling = 1e6
[damping]
kind = "local"
coefficient = 0.3
[output]
history_every_time = 0.01
snapshot_every_time = 0.1
checkpoint_every_wall_seconds = 0.0
)";

}  // namespace pbpm::test
