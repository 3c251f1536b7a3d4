# objectives: design -> DEM run -> objective values; single-ball trajectory (SUNDIALS CVODE); empirical power.
# SUNDIALS stays PRIVATE: its headers appear only in trajectory.cpp and grinding/pbm.cpp.
add_library(liftopt_objectives trajectory.cpp empirical_power.cpp mill_objectives.cpp objective_table.cpp charge_profile.cpp
            grinding/ore.cpp grinding/appearance.cpp grinding/pbm.cpp grinding/breakage_rates.cpp grinding/grinding.cpp)
add_library(liftopt::objectives ALIAS liftopt_objectives)
target_link_libraries(liftopt_objectives PUBLIC liftopt::core liftopt::geometry liftopt::dem
                      PRIVATE SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared)
