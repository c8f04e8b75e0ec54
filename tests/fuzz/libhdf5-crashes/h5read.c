/* Reads /labels of an HDF5 file with nothing but libhdf5 calls, to tell a
 * crash inside libhdf5 from one in cellfield (docs/fuzzing.md):
 *   gcc h5read.c -o h5read $(pkg-config --cflags --libs hdf5-serial)
 *   ./h5read accum-read-null-dopen.h5   # SIGSEGV in H5Dopen2 with libhdf5 1.10.8
 *   ./h5read memcpyvv-null-dread.h5     # SIGSEGV in H5Dread with libhdf5 1.10.8 */
#include <hdf5.h>
#include <stdio.h>
#include <stdlib.h>

int main(int argc, char** argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: %s FILE.h5\n", argv[0]);
    return 2;
  }
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  const hid_t f = H5Fopen(argv[1], H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return puts("H5Fopen failed"), 1;
  const hid_t d = H5Dopen2(f, "/labels", H5P_DEFAULT);
  if (d < 0) return puts("H5Dopen2 failed"), 1;
  const hid_t s = H5Dget_space(d);
  hsize_t dims[32];
  const int rank = H5Sget_simple_extent_ndims(s);
  if (rank < 0 || rank > 32 || H5Sget_simple_extent_dims(s, dims, NULL) < 0)
    return puts("bad dataspace"), 1;
  size_t n = 1;
  for (int i = 0; i < rank; ++i) n *= (size_t)dims[i];
  if (n > ((size_t)1 << 26)) return puts("too large"), 1;
  long long* buf = malloc((n ? n : 1) * sizeof *buf);
  const herr_t st = H5Dread(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
  printf("rank %d, %zu values, H5Dread %s\n", rank, n, st < 0 ? "failed" : "ok");
  free(buf);
  H5Sclose(s);
  H5Dclose(d);
  H5Fclose(f);
  return 0;
}
