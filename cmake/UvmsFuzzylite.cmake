# fuzzylite (Debian libfuzzylite-dev) ships only a pkg-config file; it is a test and
# benchmark oracle, never linked into the product.
if(NOT TARGET PkgConfig::fuzzylite)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(fuzzylite REQUIRED IMPORTED_TARGET GLOBAL fuzzylite)
endif()
