# Tests of the coupling (flotsam::coupling), one executable per subject.
flotsam_add_test(test_coupling unit flotsam::coupling test_static_walls.cpp)
flotsam_add_test(test_shape_sampling unit flotsam::coupling test_shape_sampling.cpp)
flotsam_add_test(test_coupling_api unit flotsam::coupling test_coupling_api.cpp)
flotsam_add_test(test_coupling_physics physics flotsam::coupling test_coupling_physics.cpp)
flotsam_add_test(test_coupling_bodies physics flotsam::coupling test_coupling_bodies.cpp)
