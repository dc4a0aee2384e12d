# emulator/bus: the shared wire (lss_bus), the fault-kind table (lss_faults, std
# only: read by the bus and the control plane) and the kinematic plant
# (lss_kinematic_plant, used by the transcripts and --physics kinematic).
add_library(lss_faults STATIC faults.cpp)
target_include_directories(lss_faults PUBLIC ${LSS_INCLUDE_ROOT})

add_library(lss_kinematic_plant STATIC kinematic_plant.cpp)
target_include_directories(lss_kinematic_plant PUBLIC ${LSS_INCLUDE_ROOT})

add_library(lss_bus STATIC broadcast_slots.cpp bus.cpp fault_effects.cpp host_line.cpp observers.cpp power.cpp scheduler.cpp wire.cpp)
target_include_directories(lss_bus PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_bus PUBLIC lss_servo lss_protocol lss_kinematic_plant lss_faults)
