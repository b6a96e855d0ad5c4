//! The unit tests of `conic`.
use super::*;

#[test]
fn the_permutation_is_clarabels_column_order() {
    // rows put row by row: (0,0) (0,2) (1,1) (1,2) (2,0)
    let (ri, ci) = (vec![0, 0, 1, 1, 2], vec![0, 2, 1, 2, 0]);
    let perm = csc_permutation(&ri, &ci).unwrap();
    let v = [1.0, 2.0, 3.0, 4.0, 5.0];
    let a = CscMatrix::new_from_triplets(3, 3, ri.clone(), ci.clone(), v.to_vec());
    let mut nzval = vec![0.0; v.len()];
    for (&place, &x) in perm.iter().zip(&v) {
        nzval[place] = x;
    }
    assert_eq!(nzval, a.nzval);
    assert_eq!(perm, vec![0, 3, 2, 4, 1]);
    // two coefficients at one place: no permutation (Clarabel would add them)
    assert!(csc_permutation(&[0, 1, 0], &[1, 1, 1]).is_none());
}
