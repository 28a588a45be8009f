/* cmp_stats.h - Student t tails for the batch-means gates.
 *
 * The normal, chi-square and Sidak functions come from the core's stats module (src/include/penumbra/util/stats.h);
 * only the t distribution, which nothing else in the project needs yet, lives here. Accuracy
 * ~1e-12 relative, checked in tests/compare/test_gates.c against scipy. */
#ifndef PN_CMP_STATS_H
#define PN_CMP_STATS_H

#ifdef __cplusplus
extern "C" {
#endif

/* Student t with nu degrees of freedom: two-sided tail P(|T| >= |t|). */
double pn_cmp_t_two_sided_p(double t, double nu);
/* The standard-normal score with the same two-sided tail and sign as t (the probability
 * integral transform), so one set of normal-theory gates serves batch-means estimates. */
double pn_cmp_t_to_z(double t, double nu);

#ifdef __cplusplus
}
#endif
#endif
